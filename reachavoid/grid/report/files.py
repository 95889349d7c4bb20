"""The files of ``reachavoid synth`` under ``build/<name>/`` and the content of summary.json.

The command writes them into a staged folder (:mod:`reachavoid.common.staging`), which
is put in place only when every file is written; summary.json is written last
(:meth:`reachavoid.common.staging.Staged.write_last`) from the results in memory.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SizeLimitError
from reachavoid.common.staging import atomic_write
from reachavoid.grid.check.verify import CheckReport
from reachavoid.grid.control.automaton import counter_play, enumerate_automaton
from reachavoid.grid.model.games import CSV_LIMIT
from reachavoid.grid.report.limits import REGION_LIMIT
from reachavoid.grid.solve.spectext import TEXT_LIMIT, spec_text
from reachavoid.grid.solve.synthesis import SynthesisResult

__all__ = ["summary", "write_outputs", "WINNING_LIST_LIMIT", "DRAW_LIMIT"]

#: Winning pairs listed in summary.json up to this many.
WINNING_LIST_LIMIT = 10_000
#: Automata enumerated and drawn up to this many states.
DRAW_LIMIT = 400
#: games.csv is written by ``synth`` up to this many games (about 1 s); larger
#: tables only on request, with ``reachavoid games --table``.
REPORT_CSV_LIMIT = 100_000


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
        "engine_choice": res.choice.to_json() if res.choice is not None else None,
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
            "products": report.products,
            "explicit_transitions": report.explicit_transitions,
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


def write_outputs(
    res: SynthesisResult, report: CheckReport, out: Path, figures: bool = True, dots: Any = None
) -> tuple[dict, list[Path]]:
    """Write spec.txt, games.csv and, with ``figures``, strategy.dot/.png and winning_region.png
    into the folder ``out``; returns (summary.json's additions, the files written).

    ``dots``, a :class:`reachavoid.viz.automaton.DotBatch`, gets the PNG renders
    (they are written when the caller finishes it); without it they are rendered here.

    The additions hold ``outputs``: each output's file name (relative to the
    folder) or ``"not written: <reason>"``. summary.json itself is written by
    the command, last.
    """
    written: list[Path] = []
    extra: dict[str, Any] = {"outputs": {}}
    part = res.spec.abstraction.partition

    def note(key: str, path: Path | None, why: str = "") -> None:
        extra["outputs"][key] = path.name if path is not None else f"not written: {why}"
        if path is not None:
            written.append(path)

    if part.size <= TEXT_LIMIT:
        p = out / "spec.txt"
        atomic_write(p, spec_text(res.spec))
        note("spec", p)
    else:
        note("spec", None, f"more than {TEXT_LIMIT} cells")
    games = res.spec.games
    if games is None:  # a free defender plays no games: none are computed for the report
        note("games", None, "the defender is free: no matrix games are played (see `reachavoid games`)")
    else:
        extra["games"] = games.count_note()
        if games.n_games <= REPORT_CSV_LIMIT:
            p = out / "games.csv"
            games.write_csv(p)
            note("games", p)
        else:
            note("games", None, f"more than {REPORT_CSV_LIMIT} games (`reachavoid games --table CSV` "
                 f"writes up to {CSV_LIMIT})")
    extra["strategy_states"] = None
    if res.realizable:
        _automaton(res, out, note, extra, figures, dots)
    elif res.counter is not None:  # (omega's generic engine gives no counterstrategy)
        play = counter_play(res)
        extra["counterstrategy_play"] = [list(x) for x in play]
    _region(res, out, note, figures)
    from reachavoid.grid.report.values import write_grid_values  # values.npz, values.png

    extra["values"] = write_grid_values(res, out, note, figures)
    return extra, written


_NO_FIGURES = "figures were not asked for (--no-figures)"


def _automaton(res: SynthesisResult, out: Path, note, extra: dict, figures: bool, dots: Any) -> None:
    """strategy.dot and strategy.png: enumerated only to be drawn, and only up to DRAW_LIMIT states."""
    why = _NO_FIGURES if not figures else (
        f"engine {res.engine!r} keeps no strategy to enumerate" if res.strategy is None else None)
    if why is not None:
        note("strategy_dot", None, why)
        note("strategy_png", None, why)
        return
    try:
        auto = enumerate_automaton(res, limit=DRAW_LIMIT)
    except SizeLimitError as exc:
        note("strategy_dot", None, str(exc))
        note("strategy_png", None, str(exc))
        return
    from reachavoid.viz.automaton import automaton_dot, render_dot  # only where a figure is drawn

    extra["strategy_states"] = auto.size
    p = out / "strategy.dot"
    dot = automaton_dot(auto, title=f"{res.scenario.name}: defender automaton")
    atomic_write(p, dot)
    note("strategy_dot", p)
    p = out / "strategy.png"
    if dots is not None:
        dots.add(dot, p)
    else:
        render_dot(dot, p)
    note("strategy_png", p)


def _region(res: SynthesisResult, out: Path, note, figures: bool) -> None:
    """winning_region.png, up to REGION_LIMIT cells."""
    size = res.spec.abstraction.partition.size
    if not figures:
        note("winning_region", None, _NO_FIGURES)
        return
    if size > REGION_LIMIT:
        note("winning_region", None, f"{size} cells: the picture is drawn up to {REGION_LIMIT} cells "
             "(`reachavoid.viz.plot_winning_region` draws it)")
        return
    from reachavoid.viz.raster import winning_region_png  # Pillow: no matplotlib to import

    try:
        p = out / "winning_region.png"
        winning_region_png(res, p)
        note("winning_region", p)
    except SizeLimitError as exc:
        note("winning_region", None, str(exc))
