"""The robots' game: a continuous reach-avoid game and its sound finite abstraction.

Data flow, one module per stage::

    scenario (ContinuousScenario)
      -> geometry (exact box distances, free space, the defender-move predicate)
      -> certificates (the guard lemma) -> abstraction (cells, moves, terminal sets)
      -> solve (bit-packed greatest fixpoint, Moore round)
      -> result (ContinuousResult: defender_wins, defender_move) -> cli / viz

The theorem and its proof are in docs/SEMANTICS.md, "The continuous game".
"""

from reachavoid.continuous.result import Action, ContinuousResult, solve_continuous
from reachavoid.continuous.scenario import ContinuousScenario

__all__ = ["Action", "ContinuousResult", "ContinuousScenario", "solve_continuous"]
