"""Solving the robots' game: the finite game, the certificates (guard, interception, escape) and the three-valued verdict."""
