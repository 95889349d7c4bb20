"""Independent checks of joint synthesis."""
