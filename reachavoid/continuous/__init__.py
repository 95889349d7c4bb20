"""The robots' game: a continuous reach-avoid game and its sound finite abstraction.

Data flow, one module per stage::

    scenario (ContinuousScenario)
      -> geometry (exact box distances, free space, the defender-move predicate)
      -> certificates (the guard lemma) -> abstraction (cells, moves, terminal sets)
      -> solve (bit-packed greatest fixpoint, Moore round)
      -> result (ContinuousResult: defender_wins, defender_move) -> cli / viz

The theorem and its proof are in docs/SEMANTICS.md, "The continuous game".
Several defenders (``defenders=(...)``): team (k abstractions, joint solver) ->
team_result (TeamResult) -> team_cli.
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
#: module, which imports the light ``continuous.scenario``, not the solver.
_LAZY = {"Action": "result", "ContinuousResult": "result", "solve_continuous": "result",
         "TeamResult": "team_result", "solve_team_continuous": "team_result"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"reachavoid.continuous.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'reachavoid.continuous' has no attribute {name!r}")


#: ``__all__`` holds the names defined here; the solver's names (``_LAZY``) are
#: documented in their modules, ``continuous.result`` and ``continuous.team_result``.
__all__ = ["ContinuousScenario"]
