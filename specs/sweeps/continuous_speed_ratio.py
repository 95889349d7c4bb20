"""The robots' game: the certified share of start pairs against v_d/v_a and the capture radius.

``reachavoid sweep specs/sweeps/continuous_speed_ratio.py`` solves the finite
abstraction of each case (:mod:`reachavoid.continuous`) and records whether
the defender wins from the starts below and the share of (attacker cell,
defender cell) pairs it is certified to win from. The attacker's speed is 1,
so ``defender_speed`` is the speed ratio v_d/v_a.
"""

from reachavoid import ContinuousScenario

base = ContinuousScenario(
    domain=(0.0, 0.0, 10.0, 10.0),
    obstacles=[],
    target=(7.0, 6.0), target_radius=0.3,
    attacker_speed=1.0, defender_speed=1.0, capture_radius=0.6,
    attacker=(1.0, 1.0), defender=(9.0, 1.0),
    resolution=32,
)

grid = {
    "defender_speed": [0.6, 0.8, 1.0, 1.25, 1.5],
    "capture_radius": [0.3, 0.6, 1.0, 1.5],
}
