"""The robots' game in an open square: equal speeds, a small disk target.

The defender starts closer to the target than the attacker (after the capture
radius's head start), so the guard lemma already certifies the start; the
certified region pictures show every other start too.
"""

from reachavoid import ContinuousScenario

scenario = ContinuousScenario(
    domain=(0.0, 0.0, 10.0, 10.0),
    obstacles=[],
    target=(7.0, 6.0), target_radius=0.3,
    attacker_speed=1.0, defender_speed=1.0, capture_radius=0.6,
    attacker=(1.0, 1.0), defender=(9.0, 1.0),
    resolution=64,
)

#: What the tests confirm: the start pair is a certified defender win.
expected_defender_wins = True
