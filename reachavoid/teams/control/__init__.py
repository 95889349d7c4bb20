"""Playing team strategies."""
