"""What a continuous command writes and prints: summary.json, the query's answer file, the region slices."""
