"""What every game uses, below everything else: errors, resources (memory and time models), staging of outputs, interruption, timing, progress, BDD helpers.

Nothing here imports another part of reachavoid."""
