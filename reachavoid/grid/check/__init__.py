"""Independent checks of what the solvers report: symbolic closure, the rank certificate, explicit-state checks."""
