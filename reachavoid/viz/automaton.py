"""The defender's synthesized automaton as Graphviz DOT (Fig. 3), and rendering DOT to files.

Large automata are summarised by their strongly connected components
(:func:`networkx.condensation`); :func:`render_dot` runs the graphviz ``dot``
binary and writes its output atomically.
"""

from __future__ import annotations

import html
import subprocess
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import graphviz

from reachavoid.common.errors import RenderError
from reachavoid.grid.control.automaton import Automaton
from reachavoid.viz._light import ATTACKER, DEFENDER, PathLike, _atomic

__all__ = ["SUMMARY_LIMIT", "SUMMARY_NODES", "automaton_dot", "render_dot", "render_dots", "DotBatch"]

#: Automata with more states than this are drawn as a summary (condensed SCCs).
SUMMARY_LIMIT = 60
#: Most nodes of a summary graph; smaller SCCs beyond that are merged into one node.
SUMMARY_NODES = 40


# ---------------------------------------------------------------- automaton (Fig. 3)


def _digraph(title: str | None, note: str, rankdir: str = "LR") -> graphviz.Digraph:
    """A digraph with the house style; the label is ``title`` over a smaller ``note``."""
    g = graphviz.Digraph("automaton")
    g.attr(rankdir=rankdir, fontname="Helvetica", fontsize="14", labelloc="t", nodesep="0.3")
    lines = [html.escape(x) for x in (title or "").splitlines()]
    small = "<BR/>".join(html.escape(x) for x in note.splitlines())
    g.attr(label=f"<{'<BR/>'.join(lines + [''])}<FONT POINT-SIZE='10'>{small}</FONT>>")
    g.attr(
        "node",
        fontname="Helvetica",
        fontsize="12",
        shape="circle",
        style="filled",
        fillcolor="#e8f0fb",
        color=DEFENDER,
        width="0.6",
        fixedsize="false",
    )
    g.attr(
        "edge",
        fontname="Helvetica",
        fontsize="9",
        color="#555555",
        fontcolor=ATTACKER,
        arrowsize="0.6",
    )
    g.node("__start", label="", shape="point", width="0.12", color="black", fillcolor="black")
    return g


def automaton_dot(
    automaton: Automaton, title: str | None = None, limit: int = SUMMARY_LIMIT
) -> str:
    """Graphviz DOT source of the defender's automaton, drawn like the paper's Fig. 3.

    Each state r is labelled with its output h(r), the defender's cell (and
    ``r<k>`` below); each edge with the input, the attacker's new cell (parallel
    edges are merged, their labels joined). The initial states are entered
    from a black dot; captured states are double circles.

    Automata with more than ``limit`` states are summarised: the strongly
    connected components (networkx) are condensed into one node each, labelled
    with their size; edges give the number of transitions between components.
    """
    if automaton.size > limit:
        return _summary_dot(automaton, title)
    g = _digraph(
        title,
        f"{automaton.size} states. Node: the defender's cell h(r) (state r below it); "
        "edge: the attacker's new cell (input);\ndouble circle: captured (absorbing); "
        "black dot: initial",
    )
    for k, (a, d, captured) in enumerate(automaton.states):
        label = f"<<B>{d}</B><BR/><FONT POINT-SIZE='8'>r{k}</FONT>>"
        extra = (
            {"shape": "doublecircle", "fillcolor": "#d9f0d3", "color": "#1b7837"}
            if captured
            else {}
        )
        g.node(
            f"s{k}",
            label=label,
            tooltip=f"attacker {a}, defender {d}, captured={captured}",
            **extra,
        )
    return _edges(g, automaton)


def _edges(g: Any, automaton: Any) -> str:
    """Add the start arrows and the edges (parallel edges merged into one label); the DOT source."""
    for k in automaton.initial:
        g.edge("__start", f"s{k}", color="black")
    merged: dict[tuple[int, int], list[str]] = defaultdict(list)
    for src, cell, dst in automaton.edges:
        merged[(src, dst)].append(cell)
    for (src, dst), cells in merged.items():
        g.edge(f"s{src}", f"s{dst}", label=_join(cells))
    return g.source


def _join(cells: list[str], most: int = 4) -> str:
    cells = sorted(set(cells))
    shown = ", ".join(cells[:most])
    return shown + (f", +{len(cells) - most}" if len(cells) > most else "")


def _summary_groups(automaton: Automaton) -> tuple[dict[int, str], dict[str, list[int]], list[int]]:
    """Group states for the summary: cyclic SCCs, captured states, transient states by step.

    Returns the group of every state, the members of every group, and the BFS
    depth (steps from an initial state) of every state.
    """
    import networkx as nx  # only for the summaries of large automata

    graph = nx.DiGraph()
    graph.add_nodes_from(range(automaton.size))
    graph.add_edges_from((s, t) for s, _, t in automaton.edges)
    depth = [0] * automaton.size
    seen = dict(nx.multi_source_dijkstra_path_length(graph, set(automaton.initial)))
    for k, v in seen.items():
        depth[k] = int(v)
    cond = nx.condensation(graph)
    cyclic = []
    group: dict[int, str] = {}
    for c in cond.nodes:
        members = sorted(cond.nodes[c]["members"])
        if all(automaton.states[k][2] for k in members):
            for k in members:
                group[k] = "captured"
        elif len(members) == 1 and not graph.has_edge(members[0], members[0]):
            group[members[0]] = f"step{depth[members[0]]}"
        else:
            cyclic.append(members)
    cyclic.sort(key=lambda m: (-len(m), m[0]))
    for rank, members in enumerate(cyclic):
        name = f"scc{rank}" if rank < SUMMARY_NODES else "cycles"
        for k in members:
            group[k] = name
    groups: dict[str, list[int]] = defaultdict(list)
    for k in range(automaton.size):
        groups[group[k]].append(k)
    return group, dict(groups), depth


def _summary_dot(automaton: Automaton, title: str | None) -> str:
    """A large automaton summarised: its strongly connected components condensed.

    Components with a cycle are one node each (labelled with their size and the
    defender's cells); the captured states, all absorbing, are one node; the
    remaining (transient, one-state) components are grouped by the number of
    steps from the initial states. Edges give the number of transitions.
    """
    group, groups, depth = _summary_groups(automaton)
    n_scc = sum(1 for g in groups if g.startswith("scc"))
    g = _digraph(
        title,
        f"summary of {automaton.size} states and {len(automaton.edges)} transitions: "
        f"strongly connected components condensed ({n_scc} with cycles);\n"
        "edge labels: number of transitions",
        rankdir="TB",
    )
    g.attr("node", shape="box", style="rounded,filled")
    init = {group[k] for k in automaton.initial}

    def order(name: str) -> tuple[int, int]:
        members = groups[name]
        return (min(depth[k] for k in members), min(members))

    for name in sorted(groups, key=order):
        members = groups[name]
        cells = _join(sorted({automaton.states[k][1] for k in members}), 6)
        n = len(members)
        plural = "s" * (n > 1)
        extra: dict[str, str] = {}
        if name == "captured":
            label = f"captured: {n} absorbing state{plural}\ndefender in {cells}"
            extra = {"peripheries": "2", "fillcolor": "#d9f0d3", "color": "#1b7837"}
        elif name.startswith("step"):
            label = f"{n} transient state{plural}, step {name[4:]}\ndefender in {cells}"
            extra = {"fillcolor": "#f4f4f4", "color": "#777777"}
        elif name == "cycles":
            label = f"{n} states in smaller cyclic components\ndefender in {cells}"
        else:
            label = f"SCC of {n} state{plural} (cycles)\ndefender in {cells}"
        if name in init:
            label = "initial\n" + label
        g.node(name, label=label, **extra)
    for name in sorted(init):
        g.edge("__start", name, color="black")
    weight: dict[tuple[str, str], int] = defaultdict(int)
    for s, _, t in automaton.edges:
        if group[s] != group[t]:
            weight[(group[s], group[t])] += 1
    for (src, dst), w in weight.items():
        g.edge(src, dst, label=str(w), fontcolor="#555555")
    return g.source


def automaton_svg(automaton: Automaton, title: str | None = None) -> bytes:
    """The automaton of :func:`automaton_dot` as SVG (``dot`` in memory; the viewer's picture)."""
    return graphviz.Source(automaton_dot(automaton, title)).pipe(format="svg")


def render_dot(dot_source: str, png_path: PathLike, fmt: str | None = None) -> Path:
    """Render DOT source with the graphviz ``dot`` binary, atomically; returns the path.

    The output format follows the suffix of ``png_path`` (png, svg, pdf) unless ``fmt`` is given.
    """
    return render_dots([(dot_source, png_path)], fmt)[0]


def render_dots(jobs: Sequence[tuple[str, PathLike]], fmt: str | None = None) -> list[Path]:
    """Render several DOT sources at once: one ``dot`` process each, all started before any is
    awaited (each file written atomically, as by :func:`render_dot`); returns the paths."""
    with DotBatch() as batch:
        for src, path in jobs:
            batch.add(src, path, fmt)
        return batch.finish()


class DotBatch:
    """DOT renders started now and awaited later, so that ``dot`` runs while Python goes on.

    :meth:`add` starts one ``dot`` process; :meth:`finish` waits for every one and
    then writes their files atomically (none is written if one failed: the first
    failure is raised, a :class:`RenderError`). Leaving the ``with`` block kills
    the processes still running (an error, an interrupt, or no :meth:`finish`).
    """

    def __init__(self) -> None:
        self._jobs: list[tuple[subprocess.Popen[bytes], Path, str]] = []

    def add(self, dot_source: str, path: PathLike, fmt: str | None = None) -> Path:
        """Start rendering ``dot_source`` into ``path`` (format: ``fmt``, else the suffix)."""
        out_fmt = fmt or Path(path).suffix.lstrip(".").lower() or "png"
        self._jobs.append((_start_dot(dot_source, out_fmt), Path(path), out_fmt))
        return Path(path)

    def finish(self) -> list[Path]:
        """Wait for every render and write the files; returns their paths."""
        jobs, self._jobs = self._jobs, []
        try:
            done = [_finish_dot(proc, out_fmt) for proc, _, out_fmt in jobs]
        finally:
            _kill(jobs)
        failed = [d for d in done if isinstance(d, RenderError)]
        if failed:
            raise failed[0]
        return [_write(path, data) for (_, path, _), data in zip(jobs, done) if isinstance(data, bytes)]

    def __enter__(self) -> DotBatch:
        return self

    def __exit__(self, *exc: object) -> None:
        jobs, self._jobs = self._jobs, []
        _kill(jobs)


def _write(path: Path, data: bytes) -> Path:
    def write(tmp: str) -> None:
        Path(tmp).write_bytes(data)

    return _atomic(path, write)


def _kill(jobs: list[tuple[subprocess.Popen[bytes], Path, str]]) -> None:
    for proc, _, _ in jobs:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()


def _start_dot(dot_source: str, out_fmt: str) -> subprocess.Popen[bytes]:
    """A ``dot -T<fmt>`` process that has been given all its input (its output is read later)."""
    try:
        proc = subprocess.Popen(["dot", f"-T{out_fmt}"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    except FileNotFoundError:
        raise RenderError(
            "the graphviz `dot` binary is not on PATH (Debian: apt-get install graphviz)"
        ) from None
    assert proc.stdin is not None
    try:
        proc.stdin.write(dot_source.encode())
    except BrokenPipeError:  # dot stopped reading (a syntax error): its stderr says why
        pass
    try:
        proc.stdin.close()
    except BrokenPipeError:
        pass
    proc.stdin = None  # all given: communicate() only reads the output
    return proc


def _finish_dot(proc: subprocess.Popen[bytes], out_fmt: str) -> bytes | RenderError:
    """The picture a started ``dot`` wrote, or the error saying why it failed."""
    out, err = proc.communicate(timeout=120)
    if proc.returncode != 0:
        msg = err.decode(errors="replace").strip().splitlines()
        return RenderError(f"dot -T{out_fmt} failed: {msg[0] if msg else f'exit {proc.returncode}'}")
    return out
