"""Driving robots in the robots' game: the certified controllers, attacker policies, closed loops and saved strategies."""
