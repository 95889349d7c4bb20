"""The files ``reachavoid synth`` writes beyond :mod:`reachavoid.grid.report.files`: the story and the strategy.

- ``strategy_counter.dot`` / ``.png``: the attacker's counterstrategy automaton
  (unrealizable scenarios, when it has at most :data:`reachavoid.grid.control.story.DRAW_STATES` states);
- ``strategy_nearest.dot`` / ``.png``: the defender's automaton under the nearest
  reading in which it wins (Fig. 3 for the paper's Example 1);
- ``strategy.json`` / ``strategy.bdd.json``: the strategy saved for
  :func:`reachavoid.load_strategy` and ``reachavoid next``
  (``strategy_nearest.json`` / ``.bdd.json`` for the nearest reading).

The command writes them into its staged folder (:mod:`reachavoid.common.staging`).
What is not written is recorded in ``summary.json`` (``outputs``) with the
reason, and :func:`skipped` lists it for the screen; :func:`merge_summary`
joins the parts of summary.json in memory (nothing is read back from disk).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from reachavoid.common.staging import atomic_write
from reachavoid.grid.control.story import Story
from reachavoid.grid.report.files import summary
from reachavoid.grid.solve.nearest import describe
from reachavoid.grid.solve.synthesis import SynthesisResult

__all__ = ["write_story", "merge_summary", "skipped", "NOT_WRITTEN"]

#: Prefix of an ``outputs`` entry of summary.json for an output that was not written.
NOT_WRITTEN = "not written: "


class _Files:
    def __init__(self) -> None:
        self.entries: dict[str, str] = {}
        self.written: list[Path] = []

    def note(self, key: str, path: Path | None, why: str = "") -> None:
        self.entries[key] = path.name if path is not None else NOT_WRITTEN + why
        if path is not None:
            self.written.append(path)


_NO_FIGURES = "figures were not asked for (--no-figures)"


def _draw(files: _Files, key: str, out: Path, stem: str, dot: str, dots: Any) -> None:
    from reachavoid.viz.automaton import render_dot

    p = out / f"{stem}.dot"
    atomic_write(p, dot)
    files.note(f"{key}_dot", p)
    png = out / f"{stem}.png"
    if dots is not None:
        dots.add(dot, png)
    else:
        render_dot(dot, png)
    files.note(f"{key}_png", png)


def write_story(res: SynthesisResult, story: Story, out: Path,
                figures: bool = True, dots: Any = None) -> tuple[dict[str, Any], list[Path]]:
    """Write the story's automata and the saved strategies; returns (summary additions, files).

    With ``figures`` False the automata are not drawn (``--no-figures``), and
    graphviz is never imported. ``dots``, a :class:`reachavoid.viz.automaton.DotBatch`,
    gets the PNG renders (written when the caller finishes it); without it they are
    rendered here.
    """
    from reachavoid.grid.control.export import save_strategy

    files = _Files()
    extra: dict[str, Any] = {}
    name = res.scenario.name
    if res.strategy is not None:
        for p in save_strategy(res, out):
            files.written.append(p)
        files.entries["strategy_saved"] = "strategy.json"
    else:
        files.note("strategy_saved", None, f"engine {res.engine!r} keeps no strategy layers")
    if res.realizable:
        return {"outputs": files.entries}, files.written
    if story.counter is not None and not figures:
        files.note("counter_png", None, _NO_FIGURES)
    elif story.counter is not None:
        from reachavoid.viz.counter import counter_automaton_dot  # graphviz: only to draw

        dot = counter_automaton_dot(story.counter, title=f"{name}: the attacker's counterstrategy (it wins)")
        _draw(files, "counter", out, "strategy_counter", dot, dots)
    else:
        files.note("counter_png", None, story.counter_skip or "no counterstrategy")
    near = story.nearest
    if near is None:
        files.note("nearest_png", None, f"no nearest reading searched: {story.nearest_skip}")
        return {**extra, "outputs": files.entries}, files.written
    extra["nearest"] = near.to_json()
    if near.nearest is None or near.result is None:
        files.note("nearest_png", None, "the defender wins under no reading of the matrix table")
    else:
        reading = describe(near.nearest.changes)
        if story.nearest_automaton is not None and not figures:
            files.note("nearest_png", None, _NO_FIGURES)
        elif story.nearest_automaton is not None:
            from reachavoid.viz.automaton import automaton_dot

            dot = automaton_dot(story.nearest_automaton,
                                title=f"{name} under {reading}: defender automaton (Fig. 3)")
            _draw(files, "nearest", out, "strategy_nearest", dot, dots)
        else:
            files.note("nearest_png", None, story.nearest_automaton_skip or "not enumerated")
        for p in save_strategy(near.result, out, "strategy_nearest"):
            files.written.append(p)
        files.entries["strategy_nearest_saved"] = "strategy_nearest.json"
        if story.nearest_check is not None:
            extra["nearest"]["check"] = story.nearest_check.method
    return {**extra, "outputs": files.entries}, files.written


def merge_summary(res: SynthesisResult, report: Any, extra: dict[str, Any], story: dict[str, Any],
                  timings: dict[str, float]) -> dict[str, Any]:
    """summary.json's content from this run's results: :func:`reachavoid.grid.report.files.summary` with
    the additions of ``write_outputs`` and :func:`write_story` and the whole command's timings."""
    data = summary(res, report, {k: v for k, v in extra.items() if k != "outputs"})
    data.update({k: v for k, v in story.items() if k != "outputs"})
    data["outputs"] = {**extra.get("outputs", {}), **story.get("outputs", {})}
    data["timings"] = {k: round(v, 6) for k, v in timings.items()}
    return data


def skipped(files: dict[str, str]) -> list[tuple[str, str]]:
    """The ``(output, reason)`` pairs of summary.json's ``outputs`` that were not written."""
    return [(k, v[len(NOT_WRITTEN):]) for k, v in files.items() if v.startswith(NOT_WRITTEN)]
