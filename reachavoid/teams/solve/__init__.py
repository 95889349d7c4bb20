"""Solving team games: the joint game of k defenders over BDDs, several attackers by value iteration, the assignment bound."""
