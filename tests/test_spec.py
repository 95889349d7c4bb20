"""The GR(1) pieces: the paper's formulas (typos corrected) and TuLiP's own pipeline as a check."""

from __future__ import annotations

import re

import pytest

from reachavoid import load_spec
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.games import build_games
from reachavoid.grid.solve.spec import build_spec
from reachavoid.grid.solve.spectext import spec_text, to_grspec
from reachavoid.grid.solve.synthesis import solve

# Eq. (11) of the paper, with its last row corrected (◯a32, not a second ◯a33).
PAPER_11 = {
    "a11": {"a11", "a12", "a21"},
    "a12": {"a12", "a11", "a22", "a13"},
    "a13": {"a13", "a23", "a12"},
    "a21": {"a21", "a11", "a22", "a31"},
    "a22": {"a22", "a21", "a12", "a32", "a23"},
    "a23": {"a23", "a13", "a22", "a33"},
    "a31": {"a31", "a21", "a32"},
    "a32": {"a32", "a31", "a22", "a33"},
    "a33": {"a33", "a23", "a32"},
}


def _spec(**kw):
    sc = load_spec("specs/example1.py").with_options(**kw)
    ab = build_abstraction(sc)
    return build_spec(ab, build_games(ab))


def _section(text: str, number: str) -> str:
    start = text.index(f"({number})")
    nxt = re.search(r"\n\(\d+\)", text[start + 4 :])
    return text[start : start + 4 + nxt.start()] if nxt else text[start:]


def test_formula_11_reads_as_in_the_paper() -> None:
    text = spec_text(_spec(encoding="onehot"))
    rows = re.findall(r"\((a\d\d) → \(([^)]*)\)\)", _section(text, "11"))
    got = {lhs: {x.strip().lstrip("◯") for x in rhs.split("∨")} for lhs, rhs in rows}
    assert got == PAPER_11


def test_formulas_8_12_15_18_20() -> None:
    text = spec_text(_spec(encoding="onehot"))
    assert "(8)  phi_i^a = (a11 ∧ ¬a12 ∧ ¬a13 ∧ ¬a21 ∧ ¬a22 ∧ ¬a23 ∧ ¬a31 ∧ ¬a32 ∧ ¬a33)" in text
    assert "(15) phi_i^d = (¬d11 ∧ ¬d12 ∧ ¬d13 ∧ ¬d21 ∧ ¬d22 ∧ ¬d23 ∧ d31 ∧ ¬d32 ∧ ¬d33)" in text
    assert "(12) phi_t,win^a = (a23 → ◯a23)" in text
    assert "((d33 ∧ a33) → ◯d33)" in _section(text, "18")  # the paper's typo says ◯d12
    assert "(20) phi_g^d = ♦[(a11 ∧ d11) ∨" in text
    assert "(14) phi_g^a = ♦True" in text


def test_formula_17_contains_the_papers_worked_game() -> None:
    """Section 3.2.2: the game at d31, a11 gives ((d31 ∧ a11) → ◯d21)."""
    text = _section(spec_text(_spec(encoding="onehot")), "17")
    assert "((d31 ∧ a11) → ◯d21)" in text
    # every non-terminal pair appears exactly once on a left-hand side
    lhs = re.findall(r"\(\((d\d\d) ∧ \(?([a\d ∨]+)\)?\) →", text)
    pairs = [(d, a.strip()) for d, group in lhs for a in group.split("∨")]
    assert len(pairs) == len(set(pairs)) == 64


def test_safety_piece_for_reach_avoid() -> None:
    text = spec_text(_spec(objective="reach-avoid"))
    assert "safety: □¬(a23 ∧ ¬d23)" in text
    assert "(20) phi_g^d = □♦True" in text


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"objective": "reach-avoid", "stay": False},
        {"objective": "reach-avoid", "defender_moves": "free"},
        {"objective": "capture", "defender_moves": "free", "stay": False, "capture": "swap"},
        {"objective": "paper", "defender_moves": "free", "stay": False},
        {"objective": "reach-avoid", "capture": "swap"},
    ],
)
def test_tulip_pipeline_agrees(kw, capsys) -> None:
    """TuLiP's own synthesize (string GRSpec -> omega, enumerated) decides the same."""
    from tulip import synth

    spec = _spec(**kw)
    machine = synth.synthesize(to_grspec(spec), solver="omega")
    capsys.readouterr()  # TuLiP and omega print their verdicts
    assert (machine is not None) == solve(spec).realizable


def test_omega_semantics_are_set() -> None:
    aut = _spec().aut
    assert aut.moore is False and aut.plus_one is False and aut.qinit == "\\A \\E"
    assert type(aut.bdd).__module__ == "dd.cudd"
    assert aut.win["<>[]"] == [aut.false]
