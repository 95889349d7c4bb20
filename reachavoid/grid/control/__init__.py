"""From a strategy to robots: automata, saved strategies, the per-transition cvxpy controller and closed-loop simulation."""
