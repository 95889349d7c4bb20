"""What a grid command writes and prints; nothing here computes a result."""
