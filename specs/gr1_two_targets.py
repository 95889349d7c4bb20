"""Two targets and an attacker assumption: guard the vault P11, and service the depot P14 infinitely often.

A 6x6 grid. The built-in guard keeps the attacker off the vault P11; the
guarantee ``[]<> defender = P14`` sends the defender to the depot again and
again. An attacker that waits next to the vault makes that impossible: without
assumptions the game is unrealizable. The assumption ``[]<> attacker in home``
says the attacker returns infinitely often to its home, the east column
(``regions``); whenever it is there the defender has time to reach the depot
and come back, and the game becomes realizable.
"""

from reachavoid import GridArena, Scenario

scenario = Scenario(
    arena=GridArena(rows=6, cols=6),
    target="P11",
    attacker={"P36", "P66"},
    defender="P12",
    defender_moves="free",
    regions={"home": ("P16", "P26", "P36", "P46", "P56", "P66")},
    assumptions=("[]<> attacker in home",),
    guarantees=("[]<> defender = P14",),
)

expected_realizable = True  # and False without the assumption; both confirmed by omega's solver (tests/test_gr1_specs.py)
