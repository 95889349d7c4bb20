"""What a team command writes and prints."""
