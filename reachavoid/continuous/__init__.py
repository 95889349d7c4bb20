"""The robots' game: a continuous reach-avoid game and its sound finite abstraction.

One package per stage::

    model    the scenario (ContinuousScenario), the arena, exact geometry
    solve    the sound abstraction and its bit-packed Moore fixpoint (game), the
             certificates (guard, interception, escape), the three-valued verdict,
             ContinuousResult; several defenders: team, team_result
    control  the certified controllers, attacker policies, closed loops, saved strategies
    report   summary.json and the query's answer file

The theorem and its proof are in docs/SEMANTICS.md, "The continuous game".
"""

from typing import TYPE_CHECKING, Any

from reachavoid.continuous.model.scenario import ContinuousScenario

if TYPE_CHECKING:
    from reachavoid.continuous.solve.result import Action as Action
    from reachavoid.continuous.solve.result import ContinuousResult as ContinuousResult
    from reachavoid.continuous.solve.result import solve_continuous as solve_continuous
    from reachavoid.continuous.solve.team_result import TeamResult as TeamResult
    from reachavoid.continuous.solve.team_result import (
        solve_team_continuous as solve_team_continuous,
    )

#: Names imported on first use: ``reachavoid synth`` on a grid loads the spec
#: module, which imports the light ``continuous.model.scenario``, not the solver.
_LAZY = {"Action": "solve.result", "ContinuousResult": "solve.result", "solve_continuous": "solve.result",
         "TeamResult": "solve.team_result", "solve_team_continuous": "solve.team_result"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"reachavoid.continuous.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'reachavoid.continuous' has no attribute {name!r}")


#: ``__all__`` holds the names defined here; the solver's names (``_LAZY``) are
#: documented in their modules, ``continuous.solve.result`` and ``continuous.solve.team_result``.
__all__ = ["ContinuousScenario"]
