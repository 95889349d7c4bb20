"""What the commands print: plays with their cycle once, abbreviated paths, the time line.

Pure string formatting; nothing here computes a result.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

__all__ = ["format_play", "format_path", "time_line", "PATH_SHOWN"]

#: Paths longer than this many cells are abbreviated.
PATH_SHOWN = 12
#: Attacker policies whose play (against the positional defender) repeats once a state recurs.
POSITIONAL = ("straight", "greedy", "counter")


def format_path(cells: Sequence[str], most: int = PATH_SHOWN, sep: str = " -> ") -> str:
    """``P11 -> P12 -> ... (88 more) ... -> P99`` when longer than ``most`` cells."""
    cells = list(cells)
    if len(cells) <= most:
        return sep.join(cells)
    head, tail = cells[: most - 4], cells[-3:]
    return f"{sep.join(head)}{sep}... ({len(cells) - len(head) - len(tail)} more) ...{sep}{sep.join(tail)}"


def format_play(play: Sequence[Sequence[str]], most: int = PATH_SHOWN) -> str:
    """A deterministic play of ``(attacker, defender)`` cells, its cycle printed once.

    A play of positional strategies repeats from the first state that recurs:
    ``P11/P31 -> ... -> P21/P12, then repeats P11/P22 -> P21/P12``.
    """
    states = [f"{a}/{d}" for a, d in play]
    first: dict[str, int] = {}
    for j, s in enumerate(states):
        if s in first:
            i = first[s]
            return f"{format_path(states[:j], most)}, then repeats {format_path(states[i:j], most)}"
        first[s] = j
    return format_path(states, most)


def time_line(stages: Mapping[str, float], total: float) -> str:
    """``time: 4.52 s = startup 1.20 s + solve 0.01 s + ... + other 0.03 s`` (stages sum to total)."""
    shown = [(k, v) for k, v in stages.items() if round(v, 2) > 0 or k in ("startup", "other")]
    small = sum(v for k, v in stages.items() if (k, v) not in shown)
    parts = [f"{k} {v:.2f} s" for k, v in shown]
    if round(small, 2) > 0:
        parts.append(f"smaller stages {small:.2f} s")
    return f"time: {total:.2f} s = " + " + ".join(parts)


def synth_lines(res, report, data: dict, stages: Mapping[str, float], total: float, out, files) -> list[str]:
    """The screen summary of ``reachavoid synth`` (``data`` is summary.json)."""
    from reachavoid.grid.report.outputs import skipped

    sc = res.scenario
    names = res.spec.abstraction.partition.names
    verdict = "REALIZABLE: the defender wins" if res.realizable else "UNREALIZABLE: the attacker wins"
    lines = [
        f"{sc.name}: {verdict} ({data['solved']})",
        "  semantics: " + ", ".join(f"{k}={v}" for k, v in sc.semantics().items()),
        f"  winning set: {data['winning_count']} of {data['pairs']} pairs (attacker, defender)",
    ]
    for a, d in list(res.witness.items())[:PATH_SHOWN]:
        how = f"defender starts in {names[d]} and wins" if d >= 0 else "no defender start wins"
        lines.append(f"  attacker from {names[a]}: {how}")
    if len(res.witness) > PATH_SHOWN:
        lines.append(f"  ... and {len(res.witness) - PATH_SHOWN} more attacker starts (summary.json, 'initial')")
    if "counterstrategy_play" in data:
        lines.append("  attacker's evasion (attacker/defender cells) against a chasing defender: "
                     + format_play(data["counterstrategy_play"]))
    lines += _nearest_lines(data)
    from reachavoid.grid.report.values import value_lines

    lines += value_lines(data)
    how = f"chosen: {res.choice.reason}" if res.choice is not None else "--engine"
    lines.append(f"  engine: {res.engine} ({how})")
    checked = [x for x, ok in (("strategy", report.strategy_checked),
                               ("counterstrategy", report.counter_checked)) if ok]
    lines.append(f"  checked independently ({report.method}): "
                 + (" and ".join(checked) if checked else "the initial verdicts only (no strategy to check)"))
    lines.append("  " + time_line(stages, total))
    lines.append(f"  files: {out}/ (" + ", ".join(sorted({p.name for p in files})) + ")")
    for key, why in skipped(data.get("outputs", {})):
        lines.append(f"  skipped {key}: {why}")
    return lines


def _nearest_lines(data: dict) -> list[str]:
    from reachavoid.grid.solve.nearest import TIE_ORDER

    near = data.get("nearest")
    if not near:
        return []
    if near["nearest"] is None:
        return [f"  the defender wins under no reading of the matrix table ({near['solved']} solved)"]
    options = " | ".join(m["reading"] for m in near["minimal"])
    best = near["nearest"]
    png = data.get("outputs", {}).get("nearest_png", "")
    fig = "; Fig. 3: strategy_nearest.png" if png.endswith(".png") else ""
    return [
        f"  the defender wins if you change: {options}",
        f"  nearest reading: {best['reading']} (fewest changes; ties: cheapest first, "
        f"{' < '.join(TIE_ORDER)}): the defender wins {best['winning_count']} of "
        f"{data['pairs']} pairs, checked ({near.get('check', 'not checked')}){fig}",
    ]


def simulate_lines(r: dict, out=None) -> list[str]:
    """The screen summary of one simulated run (``r`` is its JSON; ``out`` its folder)."""
    ms = sorted(r["step_solve_ms"])
    med = ms[len(ms) // 2] if ms else 0.0
    who = "defender" if r["fallback_moves"] == 0 else "defender (CHASING FALLBACK, not the strategy)"
    if r["policy"] in POSITIONAL:  # the play is a function of the state: print its cycle once
        play = format_play(list(zip(r["attacker_plan"], r["plan"])))
        lines = [f"{r['name']}: {r['policy']} attacker vs {who} (attacker/defender cells): {play}",
                 f"  outcome {r['outcome']}, "]
    else:
        lines = [f"{r['name']}: {r['policy']} attacker {format_path(r['attacker_cells'])}",
                 f"  {who} {format_path(r['defender_cells'])}; outcome {r['outcome']}, "]
    lines[-1] += (f"plan violations {r['plan_violations']}, median controller step {med:.1f} ms")
    if r["fallback_moves"]:
        lines.append(f"  fallback_moves {r['fallback_moves']} of {r['rounds']}: the defender loses from "
                     "its start, so these moves are a chasing heuristic, not a synthesized strategy")
    lines.append("  semantics: " + ", ".join(f"{k}={v}" for k, v in r["semantics"].items()))
    where = f"{out}/ " if out is not None else ""
    lines.append(f"  files: {where}(" + ", ".join(r["files"]) + ")")
    return lines
