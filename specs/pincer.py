"""Pincer: two defenders together stop an attacker that neither stops alone.

A 5x5 room under the paper's objective (eventually capture). One defender never
corners the attacker on a grid (it has room to evade around it forever), two
defenders do: this is the cops-and-robbers number 2 of grid graphs. Either
defender alone loses from its start (tests/test_teams.py confirms this with the
explicit oracle); together they win.

Under ``reach-avoid`` with ``stay=True`` and free moves there are no pincers at
all (docs/SEMANTICS.md, "Teams"), which is why this spec asks for capture.
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=5, cols=5),
    target="P35",
    attacker="P33",
    defenders=("P11", "P55"),
    neighbours=4,
    stay=True,
    capture="same-cell",
    objective="paper",
    defender_moves="free",
)
expected_realizable = True
