"""A parameter study of the grid game: stay x capture rule x objective x grid size.

`make sweep-example` runs it (``reachavoid sweep specs/sweeps/speed_ratio.py``);
its plots show, for every pair of swept fields, the share of cases the
defender wins and the mean share of (attacker, defender) pairs it wins from.

In the grid game both players move one cell a round, so their speed ratio is 1;
the study varies the rules instead, for a free defender (any legal move). For each size n the
attacker starts in the bottom-left corner, the target is next to the top-right
corner and the defender starts in the middle of the grid. The speed ratio
itself is swept in the robots' game: specs/sweeps/continuous_speed_ratio.py.
"""

from reachavoid import GridArena, Scenario

base = Scenario(
    arena=GridArena(rows=4, cols=4),
    target="P2_3",
    attacker="P4_1",
    defender="P2_2",
    neighbours=4,
    defender_moves="free",
)


def _size(n: int) -> dict:
    """The arena and cells of an n x n grid."""
    mid = (n + 1) // 2
    return {"arena.rows": n, "arena.cols": n, "target": f"P2_{n - 1}",
            "attacker": f"P{n}_1", "defender": f"P{mid}_{mid}"}


cases = [_size(n) for n in (4, 6, 8, 10)]

grid = {
    "stay": [True, False],
    "capture": ["same-cell", "swap"],
    "objective": ["reach-avoid", "paper", "capture"],
}
