"""The robots' game around a square obstacle: the defender's straight path is blocked.

From (3, 5) the segment to the target centre (7, 6) crosses the obstacle, so the
guard lemma does not apply at the start; the finite game certifies the start by
a detour around the obstacle's corner that reaches a guard position in time.
"""

from reachavoid import ContinuousScenario

scenario = ContinuousScenario(
    domain=(0.0, 0.0, 10.0, 10.0),
    obstacles=[[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]],
    target=(7.0, 6.0), target_radius=0.3,
    attacker_speed=1.0, defender_speed=1.0, capture_radius=0.6,
    attacker=(1.0, 1.0), defender=(3.0, 5.0),
    resolution=64,
)

#: What the tests confirm: certified, by the finite game (no certificate at the start).
expected_defender_wins = True
