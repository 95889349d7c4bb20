"""The attacker's counterstrategy automaton as Graphviz DOT (the dual of Fig. 3)."""

from __future__ import annotations

import html

from reachavoid.grid.control.counter_automaton import CounterAutomaton
from reachavoid.viz._light import ATTACKER, DEFENDER
from reachavoid.viz.automaton import _digraph, _edges

__all__ = ["counter_automaton_dot"]


def counter_automaton_dot(automaton: CounterAutomaton, title: str | None = None) -> str:
    """DOT source of the attacker's counterstrategy automaton.

    Each state is labelled with the attacker's cell (bold) over the defender's
    cell; the attacker's next cell is the bold cell of every successor; each
    edge is labelled with the defender replies that lead there. States where the
    attacker stands on the target uncaptured (it has won) are double circles.
    """
    g = _digraph(
        title,
        f"{automaton.size} states. Node: attacker's cell (bold) over the defender's cell; "
        "from a node the attacker moves to the bold cell of its successors;\n"
        "edge: the defender's reply (every legal one); double circle: attacker on the target "
        "(game over); black dot: initial",
    )
    g.attr("node", color=ATTACKER, fillcolor="#fbe8e8")
    g.attr("edge", fontcolor=DEFENDER)
    for k, (a, d, won) in enumerate(automaton.states):
        label = (f"<<B>{html.escape(a)}</B><BR/><FONT POINT-SIZE='9'>{html.escape(d)}</FONT>"
                 f"<BR/><FONT POINT-SIZE='8'>r{k}</FONT>>")
        extra = {"shape": "doublecircle", "fillcolor": "#f4c7c3"} if won else {}
        g.node(f"s{k}", label=label, tooltip=f"attacker {a}, defender {d}", **extra)
    return _edges(g, automaton)
