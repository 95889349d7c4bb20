"""The robots' game: a continuous reach-avoid game and its sound finite abstraction.

Data flow: ``scenario`` (ContinuousScenario) -> ``abstraction`` (cells, moves,
terminal sets; geometry and certificates) -> ``solve`` (bit-packed fixpoint) ->
``result`` (ContinuousResult: queries and the defender's strategy). The theorem
and its proof are in docs/SEMANTICS.md, "The continuous game".
"""

from reachavoid.continuous.scenario import ContinuousScenario

__all__ = ["ContinuousScenario"]
