"""The grid game's model: the scenario a user writes, its convex cells, the players' transition systems and the matrix games of eq. (7)."""
