"""``make bench-teams``: teams, one whole process per row (load, solve, independent check).

Rows (reach-avoid, free moves, stay, 4 neighbours, n x n grids, target P2n,
attacker P11, defenders in the far corner P(n)1):

- ``joint K N``: K defenders against one attacker, exact joint synthesis plus
  the independent check; the baseline is one defender on the same grid, in
  the same run;
- ``paper K N``: the same under the paper's objective (eventually capture);
- ``game K N``: the same with game-guided defenders (each its own matrix games);
- ``assign M N``: M attackers against M defenders (random starts, seed 1),
  1v1 and 2v1 tables, matching, bound;
- ``exact M N``: the exact value of M attackers against M defenders;
- ``pincers``: on random arenas (6x6 grids with 15 % obstacles, 20 arenas per
  option set), how many (attacker, defender, defender) starts are pincers: the
  pair wins, neither alone does.

Prints one line per row with the seconds of the whole process and, for joint
rows, the ratio to the one-defender baseline; ``--long`` adds 64x64.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
PY = sys.executable
TIMEOUT = 900.0
GOALS = {("joint", 2, 32): 60.0, ("joint", 2, 64): 600.0, ("joint", 3, 16): 60.0, ("assign", 10, 64): 60.0}


def _name(i: int, j: int, n: int) -> str:
    return f"P{i}_{j}" if n >= 10 else f"P{i}{j}"


def row_joint(k: int, n: int, objective: str = "reach-avoid", moves: str = "free") -> dict:
    from reachavoid import GridArena, Scenario
    from reachavoid.teams.check.verify import check_team
    from reachavoid.teams.solve.engine import synthesize_team

    sc = Scenario(arena=GridArena(n, n), target=_name(2, n, n), attacker=_name(1, 1, n),
                  defenders=tuple(_name(n, 1, n) for _ in range(k)), defender_moves=moves, objective=objective)
    res = synthesize_team(sc)
    chk = check_team(res)
    return {"states": res.states(), "winning": res.winning_count(), "realizable": res.realizable,
            "iterations": res.iterations, "check": chk.method, "solve_s": round(res.timings["solve"], 3)}


def row_assign(m: int, n: int) -> dict:
    from reachavoid import GridArena, Scenario
    from reachavoid.teams.model.team import team_of
    from reachavoid.teams.solve.assignment import assign

    rng = random.Random(1)
    cells = [_name(i, j, n) for i in range(1, n + 1) for j in range(1, n + 1)]
    att = tuple(rng.sample(cells[: len(cells) // 2], m))
    dfd = tuple(rng.sample(cells[len(cells) // 2 :], m))
    sc = Scenario(arena=GridArena(n, n), target=_name(n // 2, n, n), attackers=att, defenders=dfd,
                  defender_moves="free", stay=False)
    asg = assign(team_of(sc))
    out = {"bound": asg.bound, "bound_1v1": asg.bound_1v1, "pincers": len(asg.pincers)}
    if m <= 2 and n <= 6:
        from reachavoid.teams.solve.attackers import solve_attackers

        out["exact"] = solve_attackers(team_of(sc)).start_value
    return out


def row_exact(m: int, n: int) -> dict:
    from reachavoid import GridArena, Scenario
    from reachavoid.teams.model.team import team_of
    from reachavoid.teams.solve.assignment import assign
    from reachavoid.teams.solve.attackers import solve_attackers

    sc = Scenario(arena=GridArena(n, n), target=_name(3, n, n),
                  attackers=tuple(_name(1 + 2 * i, 1, n) for i in range(m)),
                  defenders=tuple(_name(2 + 2 * i, n - 1, n) for i in range(m)), defender_moves="free", stay=False)
    team = team_of(sc)
    sol = solve_attackers(team)
    asg = assign(team)
    return {"exact": sol.start_value, "bound": asg.bound, "iterations": sol.iterations}


def row_pincers() -> dict:
    import itertools

    import numpy as np

    from reachavoid import GridArena, Scenario
    from reachavoid.teams.solve.engine import synthesize_team

    rng = random.Random(3)
    out = {}
    for objective, stay in (("reach-avoid", True), ("reach-avoid", False), ("capture", True), ("paper", True)):
        arenas = with_any = 0
        starts = pincer = 0
        for _ in range(20):
            names = [_name(i, j, 6) for i in range(1, 7) for j in range(1, 7)]
            obstacles = tuple(x for x in names if rng.random() < 0.15)
            free = [x for x in names if x not in obstacles]
            sc = Scenario(arena=GridArena(6, 6, obstacles=obstacles), target=rng.choice(free), attacker=free[0],
                          defenders=(free[0],), defender_moves="free", objective=objective, stay=stay)
            one = synthesize_team(sc)
            two = synthesize_team(sc.with_options(defenders=(free[0], free[0])))
            n = one.team.abstraction.partition.size
            s1 = np.array(list(itertools.product(range(n), repeat=2)))
            w1 = one.contains(s1[:, 0], s1[:, 1:]).reshape(n, n)
            s2 = np.array(list(itertools.product(range(n), repeat=3)))
            w2 = two.contains(s2[:, 0], s2[:, 1:]).reshape(n, n, n)
            capt = (s2[:, 0] == s2[:, 1]) | (s2[:, 0] == s2[:, 2])
            p = (w2 & ~w1[:, :, None] & ~w1[:, None, :]).reshape(-1) & ~capt
            arenas += 1
            with_any += bool(p.any())
            starts += int((~capt).sum())
            pincer += int(p.sum())
        out[f"{objective}{'' if stay else ' no-stay'}"] = {
            "arenas_with_pincers": f"{with_any}/{arenas}", "pincer_starts": round(pincer / starts, 4)}
    return out


ROWS = {"joint": row_joint, "paper": lambda k, n: row_joint(k, n, "paper"),
        "game": lambda k, n: row_joint(k, n, "reach-avoid", "game"), "assign": row_assign,
        "exact": row_exact, "pincers": row_pincers}


def run(args: list[str]) -> tuple[float, dict]:
    t = time.perf_counter()
    proc = subprocess.run([PY, str(Path(__file__)), "--row", *args], capture_output=True, text=True, timeout=TIMEOUT)
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        return wall, {"error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    return wall, json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--row", nargs="+", help=argparse.SUPPRESS)
    p.add_argument("--long", action="store_true", help="also 2v1 on 64x64")
    p.add_argument("--quick", action="store_true", help="small rows only")
    a = p.parse_args()
    if a.row:
        kind, *nums = a.row
        print(json.dumps(ROWS[kind](*map(int, nums))))
        return 0
    plan = [("joint", 1, 16), ("joint", 2, 16), ("joint", 3, 8), ("paper", 2, 8)]
    if not a.quick:
        plan += [("joint", 1, 32), ("joint", 2, 32), ("joint", 3, 16), ("paper", 2, 16), ("game", 2, 16),
                 ("exact", 2, 6), ("assign", 10, 64), ("pincers",)]
    if a.long:
        plan += [("joint", 1, 64), ("joint", 2, 64)]
    base: dict[int, float] = {}
    for spec in plan:
        wall, info = run([str(x) for x in spec])
        kind = spec[0]
        note = ""
        if kind == "joint" and spec[1] == 1:
            base[spec[2]] = wall
        elif kind == "joint" and spec[2] in base:
            note = f"  ratio to 1 defender: {wall / base[spec[2]]:.1f}x"
        goal = GOALS.get(tuple(spec))  # type: ignore[arg-type]
        if goal is not None:
            note += f"  goal <= {goal:.0f} s: {'met' if wall <= goal else 'MISSED'}"
        label = " ".join(str(x) for x in spec)
        print(f"{label:<16} {wall:8.2f} s  {json.dumps(info)}{note}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
