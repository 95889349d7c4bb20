"""The teams' model: a team of defenders or attackers over a grid scenario."""
