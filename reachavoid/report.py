"""The files of ``reachavoid synth`` under ``build/<name>/`` and the human summary.

Every file is written to a temporary name in the same folder and renamed, so an
interrupted run leaves no half-written result.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.automaton import counter_play, enumerate_automaton
from reachavoid.errors import SizeLimitError
from reachavoid.games import CSV_LIMIT, build_games
from reachavoid.spectext import TEXT_LIMIT, spec_text
from reachavoid.synthesis import SynthesisResult
from reachavoid.verify import CheckReport

__all__ = ["summary", "write_outputs", "atomic_write", "WINNING_LIST_LIMIT", "DRAW_LIMIT"]

#: Winning pairs listed in summary.json up to this many.
WINNING_LIST_LIMIT = 10_000
#: Automata drawn up to this many states.
DRAW_LIMIT = 400


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(tmp, mode) as fh:
        fh.write(data)
    os.replace(tmp, path)


def summary(res: SynthesisResult, report: CheckReport, extra: dict[str, Any] | None = None) -> dict:
    """The content of summary.json."""
    sc = res.scenario
    part = res.spec.abstraction.partition
    names = part.names
    out: dict[str, Any] = {
        "scenario": sc.name,
        "cells": part.size,
        "obstacles": list(part.obstacles),
        "target": sc.target,
        "attacker": list(sc.attacker),
        "defender": list(sc.defender),
        "semantics": sc.semantics(),
        "engine": res.engine,
        "realizable": res.realizable,
        "solved": _solved(sc.objective),
        "initial": {names[a]: (names[d] if d >= 0 else None) for a, d in res.witness.items()},
        "winning_count": res.winning_count(),
        "pairs": part.size * part.size,
        "iterations": res.iterations,
        "bdd_nodes": res.bdd_nodes(),
        "timings": {k: round(v, 6) for k, v in res.timings.items()},
        "check": {
            "method": report.method,
            "states": report.states,
            "transitions": report.transitions,
            "strategy": report.strategy_checked,
            "counterstrategy": report.counter_checked,
        },
    }
    if part.size * part.size <= WINNING_LIST_LIMIT:
        a, d = np.nonzero(res.winning_mask())
        out["winning"] = [[names[i], names[j]] for i, j in zip(a, d)]
    if extra:
        out.update(extra)
    return out


def _solved(objective: str) -> str:
    return {
        "reach-avoid": "safety: the attacker never stands on the target uncaptured",
        "paper": "the paper's (20): eventually capture (the attacker stays once on the target)",
        "capture": "both: never on the target uncaptured, and eventually capture",
    }[objective]


def write_outputs(res: SynthesisResult, report: CheckReport, out: Path) -> tuple[dict, list[Path]]:
    """Write summary.json, spec.txt, games.csv, strategy.dot/.png, winning_region.png."""
    from reachavoid import viz  # only here: plotting stays out of the algorithms

    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    extra: dict[str, Any] = {"files": {}}
    part = res.spec.abstraction.partition

    def note(key: str, path: Path | None, why: str = "") -> None:
        extra["files"][key] = str(path) if path is not None else f"not written: {why}"
        if path is not None:
            written.append(path)

    if part.size <= TEXT_LIMIT:
        p = out / "spec.txt"
        atomic_write(p, spec_text(res.spec))
        note("spec", p)
    else:
        note("spec", None, f"more than {TEXT_LIMIT} cells")
    pairs = part.size * part.size
    if res.spec.games is not None or pairs <= CSV_LIMIT:
        games = res.spec.games or build_games(res.spec.abstraction)
        extra["games"] = games.count_note()
        if games.n_games <= CSV_LIMIT:
            p = out / "games.csv"
            games.write_csv(p)
            note("games", p)
        else:
            note("games", None, f"more than {CSV_LIMIT} games")
    else:
        note("games", None, f"{pairs} pairs: the table is built for the game-guided defender only")
    extra["strategy_states"] = None
    if res.strategy is None:
        note("strategy_dot", None, f"engine {res.engine!r} keeps no strategy to enumerate")
    elif res.realizable:
        try:
            auto = enumerate_automaton(res)
            extra["strategy_states"] = auto.size
            p = out / "strategy.dot"
            dot = viz.automaton_dot(auto, title=f"{res.scenario.name}: defender automaton")
            atomic_write(p, dot)
            note("strategy_dot", p)
            if auto.size <= DRAW_LIMIT:
                p = out / "strategy.png"
                viz.render_dot(dot, p)
                note("strategy_png", p)
            else:
                note("strategy_png", None, f"{auto.size} states: drawn up to {DRAW_LIMIT} (strategy.dot has it)")
        except SizeLimitError as exc:
            note("strategy_dot", None, str(exc))
    elif res.counter is not None:
        play = counter_play(res)
        extra["counterstrategy_play"] = [list(x) for x in play]
    try:
        p = out / "winning_region.png"
        viz.save(viz.plot_winning_region(res), p)
        note("winning_region", p)
    except SizeLimitError as exc:
        note("winning_region", None, str(exc))
    data = summary(res, report, extra)
    p = out / "summary.json"
    atomic_write(p, json.dumps(data, indent=2) + "\n")
    written.append(p)
    return data, written
