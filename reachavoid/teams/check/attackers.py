"""Several attackers: the sampled check of the exact value (docs/SEMANTICS.md, Teams)."""

from __future__ import annotations

import itertools
import random
from typing import Any

import numpy as np

from reachavoid.common.errors import VerificationError
from reachavoid.teams.solve.attackers import (
    AttackersValue,
    resolve,
)


def check_attackers(sol: AttackersValue, samples: int = 500, seed: int = 0) -> dict[str, Any]:
    """Re-check the value on sampled states by explicit enumeration of joint moves.

    For each sampled resolved state: the number scored is at most its value; the
    value equals ``max_{a'} min_{d'}`` of the next values (the fixpoint
    equation, computed here move by move); and the defenders' reply keeps the
    value from rising for every joint attacker move. Raises on a violation.
    """
    team = sol.team
    ab = team.abstraction
    n, t = ab.partition.size, ab.target
    swap = team.scenario.capture == "swap"
    rng = random.Random(seed)
    flat = sol.value.reshape(-1)
    total = int(np.prod(sol.value.shape, dtype=np.float64))
    count = min(samples, total)
    checked = 0
    for _ in range(count):
        a = np.array([rng.randrange(n + 2) for _ in range(team.m)], dtype=np.int64)
        d = np.array([rng.randrange(n) for _ in range(team.k)], dtype=np.int64)
        a = resolve(n, t, a[None], d[None])[0]
        v = int(flat[sol.index(a[None], d[None])[0]])
        if int((a == n + 1).sum()) > v:
            raise VerificationError(f"{team.scenario.name}: a state's value is below its score")
        opts = [ab.moves[x][ab.moves[x] >= 0] if x < n else np.array([x]) for x in a]
        att = np.array(list(itertools.product(*opts)), dtype=np.int64)
        dfd = np.array(list(itertools.product(*(ab.moves[x][ab.moves[x] >= 0] for x in d))), dtype=np.int64)
        an = np.repeat(att, len(dfd), axis=0)
        dn = np.tile(dfd, (len(att), 1))
        old_a = np.repeat(a[None], len(an), 0) if swap else None
        old_d = np.repeat(d[None], len(an), 0) if swap else None
        vals = flat[sol.index(resolve(n, t, an, dn, old_a, old_d), dn)].reshape(len(att), len(dfd))
        if int(vals.min(axis=1).max()) != v:
            raise VerificationError(f"{team.scenario.name}: the value is not a fixpoint at a sampled state")
        for x in att:
            rep = np.array(sol.reply(a, d, x), dtype=np.int64)
            if not all((ab.moves[y] == z).any() for y, z in zip(d, rep)):
                raise VerificationError(f"{team.scenario.name}: the defenders' reply is illegal")
            nx = resolve(n, t, x[None], rep[None], a[None] if swap else None, d[None] if swap else None)
            if int(flat[sol.index(nx, rep[None])[0]]) > v:
                raise VerificationError(f"{team.scenario.name}: the defenders' reply lets the value rise")
            checked += 1
    return {"method": "sampled explicit", "states": count, "attacker_moves": checked}
