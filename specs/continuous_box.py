"""The robots' game under the box speed bound |u_x|, |u_y| <= v, around a square obstacle.

Both robots may move at speed v along each axis at once, so diagonally at v sqrt(2)
(docs/SEMANTICS.md, "The box speed bound"). The attacker's one-period reach is a
square, the guard certificate compares L-inf times, capture stays Euclidean. From
(3, 5) the defender's segment to the target centre crosses the obstacle, so no
certificate holds at the start: the finite game certifies it by a detour.
"""

from reachavoid import ContinuousScenario

scenario = ContinuousScenario(
    domain=(0.0, 0.0, 10.0, 10.0),
    obstacles=[[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]],
    target=(7.0, 6.0), target_radius=0.3,
    attacker_speed=1.0, defender_speed=1.0, capture_radius=0.6,
    attacker=(1.0, 1.0), defender=(3.0, 5.0),
    resolution=48,
    speed_bound="box",
)

#: What the tests confirm: certified, by the finite game (no certificate at the start).
expected_defender_wins = True
