"""Saved strategies answer next-move queries that keep the state winning (checked by the oracle).

The oracle (tests/oracle.py) solves each random scenario explicitly; every answer
of the loaded strategy must be a legal defender move (the oracle's allowed set)
into a state the oracle says is winning (or a capture).
"""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest
from oracle import moves, solve
from scenarios import random_bricks, random_grid

from reachavoid import load_strategy
from reachavoid.common.errors import QueryError
from reachavoid.grid.control.export import save_strategy
from reachavoid.grid.solve.synthesis import synthesize

KEYS = ("neighbours", "stay", "game_stay", "capture", "objective", "defender_moves")


def _oracle(sc, arena, names):
    idx = {n: k for k, n in enumerate(names)}
    return solve(arena, idx[sc.target], [idx[n] for n in sc.attacker], [idx[n] for n in sc.defender],
                 **{k: getattr(sc, k) for k in KEYS})


@pytest.mark.parametrize("seed", range(8))
def test_answers_keep_the_state_winning(tmp_path: Path, seed: int) -> None:
    rng = random.Random(1000 + seed)
    sc, arena, names = (random_bricks if seed % 4 == 3 else random_grid)(rng)
    res = synthesize(sc)
    save_strategy(res, tmp_path)
    strat = load_strategy(tmp_path / "strategy.json")
    orc = _oracle(sc, arena, names)
    idx = {n: k for k, n in enumerate(names)}
    t = idx[sc.target]
    states = sorted((a, d) for a, d in orc.winning if a != d and (a != t or sc.objective == "paper"))
    checked = 0
    for a, d in rng.sample(states, min(25, len(states))):
        choices = [a] if a == t else sorted(moves(arena, a, neighbours=sc.neighbours, stay=sc.stay))
        if sc.defender_moves == "free" or a == t:
            allowed = moves(arena, d, neighbours=sc.neighbours, stay=sc.stay)
        else:
            allowed = orc.security[(d, a)]
        for an in choices:
            ans = strat.query(names[a], names[d], names[an])
            dn = idx[ans["defender_to"]]
            assert dn in allowed, (names[a], names[d], names[an], ans)
            caught = an == dn or (sc.capture == "swap" and an == d and dn == a)
            assert ans["captured"] == caught
            assert caught or (an, dn) in orc.winning, (sc, names[a], names[d], names[an], ans)
            checked += 1
    if states:
        assert checked > 0
    losing = [(a, d) for a in range(len(names)) for d in range(len(names))
              if (a, d) not in orc.winning and a != d and a != t
              and moves(arena, a, neighbours=sc.neighbours, stay=sc.stay)]
    for a, d in losing[:3]:
        an = min(moves(arena, a, neighbours=sc.neighbours, stay=sc.stay))
        with pytest.raises(QueryError, match="does not win"):
            strat.query(names[a], names[d], names[an])

def test_same_answers_as_the_tool_and_the_table(tmp_path: Path) -> None:
    from reachavoid import load_spec

    sc = load_spec("specs/corridor8.py").with_options(objective="reach-avoid", defender_moves="free")
    res = synthesize(sc)
    save_strategy(res, tmp_path, "s")
    strat = load_strategy(tmp_path / "s.json")
    meta = json.loads((tmp_path / "s.json").read_text())
    names = res.spec.abstraction.partition.names
    assert meta["table"], "an 8x8 arena gets the plain table"
    for key, answers in list(meta["table"].items())[:40]:
        a, d = key.split("/")
        for an, dn in answers.items():
            assert strat.next(a, d, an) == dn
            assert names[res.strategy.next(names.index(a), names.index(d), names.index(an))] == dn
    assert strat.is_winning(*next(iter(meta["table"])).split("/"))


def test_cell_names_both_forms(tmp_path: Path) -> None:
    from reachavoid import load_spec

    res = synthesize(load_spec("specs/example1.py").with_options(objective="reach-avoid", stay=False,
                                                                  game_stay=False))
    save_strategy(res, tmp_path)
    strat = load_strategy(tmp_path)
    assert strat.next("P1_1", "P3_1", "P1_2") == strat.next("P11", "P31", "P12") == "P21"


def test_onehot_encoding_saves_and_answers(tmp_path: Path) -> None:
    from oracle import grid_arena

    from reachavoid import GridArena, Scenario

    sc = Scenario(arena=GridArena(3, 4), target="P24", attacker={"P11", "P31"}, defender="P33",
                  objective="capture", defender_moves="free", capture="swap", encoding="onehot")
    res = synthesize(sc)
    save_strategy(res, tmp_path)
    strat = load_strategy(tmp_path)
    arena, names = grid_arena(3, 4)
    orc = _oracle(sc, arena, names)
    idx = {n: k for k, n in enumerate(names)}
    for a, d in sorted(orc.winning):
        if a == d or a == idx["P24"]:
            continue
        for an in sorted(moves(arena, a, stay=True)):
            ans = strat.query(names[a], names[d], names[an])
            dn = idx[ans["defender_to"]]
            assert ans["captured"] or (an, dn) in orc.winning


def test_damaged_files_are_spec_errors(tmp_path: Path) -> None:
    from reachavoid import SpecError, load_spec

    res = synthesize(load_spec("specs/example1.py"))
    json_path, bdd_path = save_strategy(res, tmp_path)
    good = json_path.read_text()
    for text, needle in (("{}", "not a saved strategy"), ("[1", "cannot read"),
                         ('{"format": "reachavoid-strategy/1"}', "damaged")):
        json_path.write_text(text)
        with pytest.raises(SpecError, match=needle):
            load_strategy(tmp_path)
    json_path.write_text(good)
    bdd_path.write_text("not a dd file")
    with pytest.raises(SpecError, match="cannot load the BDDs"):
        load_strategy(json_path)
