"""Patrol and defend: keep the attacker off the target and visit two posts infinitely often.

A 64x64 grid, target P32_32 in the middle. Besides the built-in guard
(``reach-avoid``: the attacker never stands on the target uncaptured), the
defender must come back to the posts north and south of the target
infinitely often: the guarantee ``[]<> (captured | defender in {P31_32, P33_32})``.
``captured`` is part of it because a capture ends the game (both stay, SEMANTICS.md
step 1): a defender that captures the attacker has done its job. Without it the
attacker could wait next to the target until the defender must capture it on the
target, away from the posts (:func:`patrol` with ``plain=True`` shows this on a
small grid). The defender moves freely (``defender_moves="free"``); the matrix
games' security moves alone do not patrol.
"""

from reachavoid import GridArena, Scenario


def patrol(side: int = 64, plain: bool = False) -> Scenario:
    """The patrol scenario on a ``side`` x ``side`` grid (``plain``: without ``captured |``)."""
    def cell(i: int, j: int) -> str:
        return f"P{i}_{j}" if side >= 10 else f"P{i}{j}"

    m = side // 2
    posts = f"{{{cell(m - 1, m)}, {cell(m + 1, m)}}}"
    goal = f"defender in {posts}" if plain else f"captured | defender in {posts}"
    return Scenario(
        arena=GridArena(rows=side, cols=side),
        target=cell(m, m),
        attacker={cell(1, 1), cell(side, side)},
        defender=cell(m - 1, m),
        stay=True,
        objective="reach-avoid",
        defender_moves="free",
        guarantees=(f"[]<> ({goal})",),
    )


scenario = patrol(64)

expected_realizable = True  # omega's solver agrees at 8x8 and 16x16 (tests/test_gr1_specs.py); at 64x64 `synth` certifies it
