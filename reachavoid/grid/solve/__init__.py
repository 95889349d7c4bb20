"""Solving the grid game: the GR(1) specification over BDD variables, the two engines (BDDs on CUDD, bit-packed numpy) and the readings under which the defender wins."""
