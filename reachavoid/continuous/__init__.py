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

from reachavoid.continuous.result import Action, ContinuousResult, solve_continuous
from reachavoid.continuous.scenario import ContinuousScenario
from reachavoid.continuous.team_result import TeamResult, solve_team_continuous

__all__ = ["Action", "ContinuousResult", "ContinuousScenario", "TeamResult", "solve_continuous",
           "solve_team_continuous"]
