"""Teams: several defenders against one attacker (exact joint synthesis over BDDs), and
several attackers (exact value on small arenas, assignment bound on large ones).

Semantics: docs/SEMANTICS.md, section "Teams".
"""

from reachavoid.teams.model.team import Team, is_team, team_of
from reachavoid.teams.solve.defenders import TeamResult
from reachavoid.teams.solve.engine import solve_team, synthesize_team

__all__ = ["Team", "TeamResult", "is_team", "solve_team", "synthesize_team", "team_of"]
