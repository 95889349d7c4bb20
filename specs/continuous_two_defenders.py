"""Two defenders against one attacker in an open square (docs/SEMANTICS.md,
"Several defenders in the continuous game").

The attacker starts in the south-west corner; one defender stands east of the
target and one north of it. Any defender captures.
"""

from reachavoid import ContinuousScenario

scenario = ContinuousScenario(
    domain=(0.0, 0.0, 10.0, 10.0),
    obstacles=[],
    target=(5.0, 5.0), target_radius=0.2,
    attacker_speed=1.0, defender_speed=0.8, capture_radius=2.0,
    attacker=(1.0, 1.0), defenders=((8.0, 4.0), (4.0, 8.0)),
    resolution=16, cells_per_period=2.0,
)

#: What the tests confirm: the start is a certified defender win.
expected_defender_wins = True
