"""The continuous reach-avoid game: robots with speeds, a capture radius and a sound abstraction."""
