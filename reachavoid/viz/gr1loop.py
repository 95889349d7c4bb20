"""Pictures of a general GR(1) game's closed loops (small arenas): ``strategy_loop`` and ``counter_loop``.

The nodes are the states a play can reach from the initial states under the
strategy (with its goal counter ``j``) or the counterstrategy (with its memory
``z, j, i``), against every move of the other player; an edge is one round, a
node without edges a play's end (the player to move has no legal move, and
loses). Built with the explicit checks' closed loops (:mod:`reachavoid.grid.check.gr1check`,
:mod:`reachavoid.grid.check.gr1check_counter`), drawn by graphviz.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_loops", "loop_dot", "MAX_NODES"]

#: Largest closed loop drawn.
MAX_NODES = 100


def _dot(title: str, names: tuple, nodes: np.ndarray, decode, src: np.ndarray, dst: np.ndarray, start) -> str:
    lines = [f'digraph "{title}" {{', '  rankdir=LR; node [shape=box, fontsize=10];']
    moving = set(src.tolist())
    end = "no legal answer: the defender loses" if title == "counterstrategy" else "no legal attacker move"
    for u in nodes.tolist():
        a, d, k, *mem = (int(x[0]) for x in decode(np.array([u])))
        label = f"a={names[a]} d={names[d]}" + (" captured" if k else "") + "\\n" + " ".join(
            f"{m}={v}" for m, v in zip(("j",) if len(mem) == 1 else ("z", "j", "i"), mem))
        if u not in moving:
            label += f"\\n({end})"
        style = ", penwidth=2" if u in start else ""
        lines.append(f'  n{u} [label="{label}"{style}];')
    for s, t in sorted(set(zip(src.tolist(), dst.tolist()))):
        lines.append(f"  n{s} -> n{t};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def loop_dot(res: Any, counter: Any = None) -> str | None:
    """The DOT text of one closed loop from the initial states (None if larger than ``MAX_NODES``).

    The strategy's when ``counter`` is None, else the counterstrategy's from the
    initial pairs the defender loses.
    """
    from reachavoid.grid.check.gr1check import _Loop
    from reachavoid.grid.check.gr1check_counter import _Loop as _CounterLoop

    ab = res.spec.abstraction
    names = ab.partition.names
    if counter is None:
        pairs = [(a, d) for a, d in res.witness.items() if d >= 0]
        loop: Any = _Loop(res)
        a, d = (np.array(x, dtype=np.int64) for x in zip(*pairs)) if pairs else (np.zeros(0, np.int64),) * 2
        start = loop.ids(a, d, a == d, np.zeros(len(a), dtype=np.int64))
    else:
        pairs = [(a, d) for a in res.starts for d in ab.initial("defender") if not res.contains([a], [d])[0]]
        loop = _CounterLoop(res, counter)
        a, d = (np.array(x, dtype=np.int64) for x in zip(*pairs)) if pairs else (np.zeros(0, np.int64),) * 2
        start = loop.ids(a, d, a == d, *counter.initial(a, d, a == d))
    if len(start) == 0:
        return None
    nodes = loop.run(start)
    if len(nodes) > MAX_NODES:
        return None
    src = np.concatenate(loop.src) if loop.src else np.zeros(0, dtype=np.int64)
    dst = np.concatenate(loop.dst) if loop.dst else np.zeros(0, dtype=np.int64)
    title = "strategy" if counter is None else "counterstrategy"
    return _dot(title, names, nodes, loop.decode, src, dst, set(start.tolist()))


def write_loops(res: Any, counter: Any, out: Path) -> list[Path]:
    """Write ``strategy_loop.dot/.png`` and (where the defender loses from a start) ``counter_loop.dot/.png``."""
    from reachavoid.grid.report.files import atomic_write
    from reachavoid.viz.automaton import render_dots

    if res.spec.abstraction.partition.size > 64 or res.strategy is None:
        return []
    jobs = []
    for stem, who in (("strategy_loop", None), ("counter_loop", counter)):
        if stem == "counter_loop" and (counter is None or res.realizable):
            continue
        dot = loop_dot(res, who)
        if dot is not None:
            atomic_write(out / f"{stem}.dot", dot)
            jobs.append((dot, out / f"{stem}.png"))
    return render_dots(jobs) if jobs else []
