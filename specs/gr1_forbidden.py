"""A forbidden zone: the defender may never enter the cells west of the target.

A 5x7 grid, target P37. The guarantee ``[] !(defender in zone)`` keeps the
defender out of the column P16-P46 (``regions``), which the attacker may
cross; the defender has to go around through P56. It still wins from the
cells it starts in, but its winning set shrinks (summary.json,
``winning_count``: 424 pairs instead of 690 without the zone).
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=5, cols=7),
    target="P37",
    attacker="P31",
    defender="P33",
    defender_moves="free",
    regions={"zone": ("P16", "P26", "P36", "P46")},
    guarantees=("[] !(defender in zone)",),
)

expected_realizable = True  # confirmed by omega's generic solver (tests/test_gr1_specs.py)
