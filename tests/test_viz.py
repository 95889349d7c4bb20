"""Tests of reachavoid.viz: every figure is produced, written atomically, and legible.

Figures are checked for content (titles, labels, legends), files for their
format (PNG/GIF magic, Pillow frame count), DOT sources by the graphviz ``dot``
binary itself (``dot -Tsvg`` must accept them). Trajectories are a hand-made
Trajectory-like object (the figures only read attributes) plus one real
simulation of Example 1.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text
from PIL import Image

from reachavoid import viz
from reachavoid.common.errors import SpecError
from reachavoid.grid.control.automaton import Automaton, enumerate_automaton
from reachavoid.grid.model.abstraction import build_abstraction
from reachavoid.grid.model.games import build_games
from reachavoid.grid.model.partition import Partition, build_partition
from reachavoid.grid.model.scenario import GridArena, Scenario
from reachavoid.grid.solve.synthesis import SynthesisResult, synthesize
from reachavoid.specfile import load_spec

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
PNG = b"\x89PNG\r\n\x1a\n"

needs_dot = pytest.mark.skipif(
    shutil.which("dot") is None, reason="graphviz `dot` is not installed"
)


# ------------------------------------------------------------------ fixtures


@pytest.fixture(scope="module")
def example1() -> Scenario:
    return load_spec(SPECS / "example1.py")


@pytest.fixture(scope="module")
def part(example1: Scenario) -> Partition:
    return build_partition(example1)


@pytest.fixture(scope="module")
def won(example1: Scenario) -> SynthesisResult:
    """Example 1 under the paper's objective with free moves and no stay: realizable."""
    res = synthesize(example1.with_options(defender_moves="free", stay=False))
    assert res.realizable
    return res


@pytest.fixture(scope="module")
def automaton(won: SynthesisResult) -> Automaton:
    return enumerate_automaton(won)


@pytest.fixture(scope="module")
def big_automaton() -> Automaton:
    """A 6x6 reach-avoid game with free moves: over a hundred states."""
    sc = Scenario(
        arena=GridArena(rows=6, cols=6),
        target="P36",
        attacker="P11",
        defender="P65",
        objective="reach-avoid",
        defender_moves="free",
        name="grid6",
    )
    auto = enumerate_automaton(synthesize(sc))
    assert auto.size > viz.SUMMARY_LIMIT
    return auto


@dataclass
class FakeTrajectory:
    """The attributes of reachavoid.grid.control.simulate.Trajectory that the figures read."""

    scenario: str
    policy: str
    times: np.ndarray
    attacker_xy: np.ndarray
    defender_xy: np.ndarray
    attacker_cells: tuple[str, ...]
    defender_cells: tuple[str, ...]
    plan: tuple[str, ...] = ()
    outcome: str = "captured"
    plan_violations: int = 0
    step_solve_ms: tuple[float, ...] = field(default_factory=tuple)


def straight_line(part: Partition, cells: list[str], per_step: int = 5) -> np.ndarray:
    centres = np.array([part.centres[part.cell(c)] for c in cells])
    pts = [centres[0]]
    for p, q in zip(centres, centres[1:]):
        pts += [p + (q - p) * s for s in np.linspace(0, 1, per_step + 1)[1:]]
    return np.array(pts)


@pytest.fixture(scope="module")
def fake(part: Partition) -> FakeTrajectory:
    att, dfd = ["P11", "P12", "P22"], ["P31", "P32", "P22"]
    a_xy, d_xy = straight_line(part, att), straight_line(part, dfd)
    return FakeTrajectory(
        "example1",
        "path",
        np.arange(len(a_xy)) * 0.1,
        a_xy,
        d_xy,
        tuple(att),
        tuple(dfd),
        tuple(dfd),
    )


def texts(fig: Figure) -> list[str]:
    """Every text drawn in a figure: titles, labels, tick labels, legend entries."""
    fig.canvas.draw()
    return [t.get_text() for t in fig.findobj(Text) if isinstance(t, Text) and t.get_text()]


def no_temporaries(directory: Path) -> bool:
    return not [p for p in directory.iterdir() if p.name.startswith(".")]


def dot_accepts(source: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(["dot", "-Tsvg"], input=source.encode(), capture_output=True, check=False)


# ------------------------------------------------------------------ design rules


def test_only_viz_imports_matplotlib_and_graphviz() -> None:
    """docs/ARCHITECTURE.md: plotting libraries only in reachavoid/viz/, and no pyplot state even there."""
    plotting = set()
    for path in sorted((ROOT / "reachavoid").rglob("*.py")):
        tree = ast.parse(path.read_text())
        mods = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        mods |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        heavy = {m for m in mods if m.split(".")[0] in ("matplotlib", "graphviz")}
        assert "matplotlib.pyplot" not in heavy, f"{path} uses pyplot"
        if "viz" in path.relative_to(ROOT / "reachavoid").parts[:-1]:
            plotting |= heavy
        else:
            assert not heavy, f"{path.name} imports {heavy}"
    assert plotting  # the viz package does the plotting


# ------------------------------------------------------------------ partition


def test_plot_partition_labels_legend_and_file(
    tmp_path: Path, example1: Scenario, part: Partition
) -> None:
    out = tmp_path / "fig" / "partition.png"
    fig = viz.plot_partition(part, example1, path=out)
    assert isinstance(fig, Figure)
    words = texts(fig)
    assert set(part.names) <= set(words)
    assert any("target P23" in w for w in words)
    assert any("attacker start: P11" in w for w in words)
    assert any("defender start: P31" in w for w in words)
    assert any(w.startswith("example1: 9 cells") for w in words)
    assert out.read_bytes()[:8] == PNG
    assert no_temporaries(out.parent)


def test_plot_partition_without_scenario_and_with_obstacles() -> None:
    sc = load_spec(SPECS / "hexagon.py")
    part = build_partition(sc)
    words = texts(viz.plot_partition(part))
    assert "O6" in words  # obstacles are named too
    assert set(part.names) <= set(words)
    assert any("obstacle" in w for w in words)


def test_plot_partition_large_grid_has_no_cell_labels() -> None:
    sc = Scenario(
        arena=GridArena(rows=25, cols=25), target="P1_25", attacker="P1_1", defender="P25_25"
    )
    part = build_partition(sc)
    assert part.size > viz.LABEL_LIMIT
    words = texts(viz.plot_partition(part, sc))
    assert not set(part.names) & set(words)
    assert any("625 cells" in w for w in words)


def test_plot_partition_into_given_axes(example1: Scenario, part: Partition) -> None:
    fig = Figure()
    ax = fig.add_subplot(1, 2, 2)
    assert viz.plot_partition(part, example1, ax=ax) is fig
    assert ax.get_title().startswith("example1")


# ------------------------------------------------------------------ winning regions


def test_plot_winning_region_default(tmp_path: Path, won: SynthesisResult) -> None:
    fig = viz.plot_winning_region(won, path=tmp_path / "w.png")
    words = texts(fig)
    assert any(f"|W| = {won.winning_count()} of 81" in w for w in words)
    assert any("fraction of defender cells" in w for w in words)
    assert len(fig.axes) == 2  # the map and its colour bar
    assert (tmp_path / "w.png").read_bytes()[:8] == PNG


def test_plot_winning_region_slices(won: SynthesisResult) -> None:
    words = texts(viz.plot_winning_region(won, defender_cell="P31"))
    assert {"certified defender", "certified attacker", "no claim (none on a grid)"} <= set(words)
    assert any("defender in P31" in w for w in words)
    words = texts(viz.plot_winning_region(won, attacker_cell="P11"))
    assert any("attacker in P11" in w for w in words)


def test_plot_winning_region_bad_arguments(won: SynthesisResult) -> None:
    with pytest.raises(ValueError, match="at most one"):
        viz.plot_winning_region(won, defender_cell="P31", attacker_cell="P11")
    with pytest.raises(SpecError, match="unknown cell"):
        viz.plot_winning_region(won, defender_cell="P99")


def test_compare_regions(tmp_path: Path, example1: Scenario) -> None:
    sc = example1.with_options(objective="reach-avoid")
    game, free = synthesize(sc), synthesize(sc.with_options(defender_moves="free"))
    fig = viz.compare_regions(game, free, path=tmp_path / "cmp.png")
    words = texts(fig)
    assert any(f"defender_moves=game: |W| = {game.winning_count()} pairs" in w for w in words)
    assert any(f"defender_moves=free: |W| = {free.winning_count()} pairs" in w for w in words)
    assert (tmp_path / "cmp.png").stat().st_size > 1000
    other = synthesize(load_spec(SPECS / "hexagon.py"))
    with pytest.raises(ValueError, match="same arena"):
        viz.compare_regions(game, other)


# ------------------------------------------------------------------ matrix game


def test_plot_game_paper_table(tmp_path: Path, example1: Scenario, part: Partition) -> None:
    game = build_games(build_abstraction(example1)).game("P31", "P11")
    fig = viz.plot_game(game, part, path=tmp_path / "game.svg")
    words = texts(fig)
    for cell in ("0.707", "1.414", "1.000", "∞"):
        assert cell in words
    assert "★ Up (P21)" in words and "Right (P32)" in words  # the security row is marked
    assert "Down (P21)" in words and "row min" in words and "col max" in words
    assert any("maximin = 1.000, minimax = 1.000 (saddle point)" in w for w in words)
    assert (tmp_path / "game.svg").read_text().lstrip().startswith("<?xml")


# ------------------------------------------------------------------ automaton


@needs_dot
def test_automaton_dot_example1_parses(automaton: Automaton) -> None:
    src = viz.automaton_dot(automaton, title="Example 1 & <friends>")
    proc = dot_accepts(src)
    assert proc.returncode == 0, proc.stderr.decode()
    svg = proc.stdout.decode()
    # one node per state, labelled with the defender's cell; edges labelled with attacker cells
    assert len(re.findall(r"^\s*s\d+ \[", src, flags=re.M)) == automaton.size
    assert src.count("doublecircle") == sum(1 for s in automaton.states if s[2])
    assert "__start -> s0" in src
    labels = {
        (int(s), int(t)): set(lab.strip('"').split(", "))
        for s, t, lab in re.findall(
            r"^\s*s(\d+) -> s(\d+) \[label=(\"[^\"]*\"|\w+)", src, flags=re.M
        )
    }
    assert labels and all(cell in labels[(s, t)] for s, cell, t in automaton.edges)
    assert "Example 1 &amp; &lt;friends&gt;" in svg


@needs_dot
def test_automaton_dot_summary_for_large_automata(big_automaton: Automaton, tmp_path: Path) -> None:
    src = viz.automaton_dot(big_automaton, title="grid6")
    proc = dot_accepts(src)
    assert proc.returncode == 0, proc.stderr.decode()
    assert f"summary of {big_automaton.size} states" in src
    assert "SCC of" in src and "captured:" in src and "initial" in src
    nodes = re.findall(r'^\s*("?[\w]+"?) \[label=', src, flags=re.M)
    assert 2 < len(nodes) < big_automaton.size / 4
    png = viz.render_dot(src, tmp_path / "summary.png")
    assert png.read_bytes()[:8] == PNG


@needs_dot
def test_summary_forced_on_a_small_automaton(automaton: Automaton) -> None:
    src = viz.automaton_dot(automaton, limit=5)
    assert "summary of" in src
    assert dot_accepts(src).returncode == 0


@needs_dot
def test_render_dot_atomic_and_errors(automaton: Automaton, tmp_path: Path) -> None:
    out = tmp_path / "a.png"
    viz.render_dot(viz.automaton_dot(automaton), out)
    first = out.read_bytes()
    assert first[:8] == PNG
    with pytest.raises(viz.RenderError, match="dot -Tpng failed"):
        viz.render_dot("digraph { a -> }", out)
    assert out.read_bytes() == first  # a failed render leaves the old file alone
    assert no_temporaries(tmp_path)
    svg = viz.render_dot(viz.automaton_dot(automaton), tmp_path / "a.svg")
    assert "<svg" in svg.read_text()


def test_render_dot_without_dot_binary(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(viz.RenderError, match="not on PATH"):
        viz.render_dot("digraph { a }", tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ trajectories


def test_plot_trajectory_fake(
    tmp_path: Path, fake: FakeTrajectory, part: Partition, example1: Scenario
) -> None:
    fig = viz.plot_trajectory(fake, part, example1, path=tmp_path / "t.png")
    words = texts(fig)
    assert any(w.startswith("example1: captured") for w in words)
    assert "attacker: P11 → P12 → P22" in words and "defender: P31 → P32 → P22" in words
    assert "start" in words and "end" in words and "target P23" in words
    ax = fig.axes[0]
    styles = {line.get_linestyle() for line in ax.get_lines() if np.size(line.get_xdata()) > 2}
    assert {"-", ":"} <= styles  # attacker solid, defender dotted
    assert (tmp_path / "t.png").read_bytes()[:8] == PNG


def test_plot_trajectory_long_path_and_violations(part: Partition) -> None:
    cells = ["P11", "P12", "P11"] * 5
    xy = straight_line(part, cells, per_step=2)
    traj = FakeTrajectory(
        "loop",
        "random",
        np.arange(len(xy)) * 0.1,
        xy,
        xy[::-1],
        tuple(cells),
        tuple(cells),
        outcome="time-limit",
        plan_violations=2,
    )
    words = texts(viz.plot_trajectory(traj, part))
    assert any("time-limit (2 plan violations)" in w for w in words)
    assert any("…" in w for w in words)  # long discrete paths are shortened in the legend


def test_plot_trajectory_real_simulation(won: SynthesisResult, part: Partition) -> None:
    from reachavoid.grid.control.simulate import simulate

    traj = simulate(won, policy="path", attacker_path=["P11", "P12", "P22", "P32", "P33"])
    fig = viz.plot_trajectory(traj, part, won.scenario)
    words = texts(fig)
    assert any(w.startswith(f"example1: {traj.outcome}") for w in words)
    assert any(w.startswith("defender: " + " → ".join(traj.defender_cells[:2])) for w in words)


def test_animate_trajectory(
    tmp_path: Path, fake: FakeTrajectory, part: Partition, example1: Scenario
) -> None:
    out = viz.animate_trajectory(
        fake, part, tmp_path / "anim" / "t.gif", example1, fps=10, max_frames=6
    )
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert 2 <= getattr(im, "n_frames", 1) <= 6 + 5
    assert no_temporaries(out.parent)


def test_animate_empty_trajectory_is_an_error(
    fake: FakeTrajectory, part: Partition, tmp_path: Path
) -> None:
    empty = FakeTrajectory("e", "path", np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)), (), ())
    with pytest.raises(ValueError, match="no samples"):
        viz.animate_trajectory(empty, part, tmp_path / "e.gif")
    assert not (tmp_path / "e.gif").exists()


# ------------------------------------------------------------------ files


def test_save_is_atomic(tmp_path: Path, example1: Scenario, part: Partition) -> None:
    out = tmp_path / "p.png"
    out.write_bytes(b"old")

    class Boom(Exception):
        pass

    def fail(tmp: str) -> None:
        Path(tmp).write_bytes(b"half")
        raise Boom

    with pytest.raises(Boom):
        viz._atomic(out, fail)
    assert out.read_bytes() == b"old" and no_temporaries(tmp_path)
    viz.save(viz.plot_partition(part, example1), out)
    assert out.read_bytes()[:8] == PNG
    assert out.stat().st_mode & 0o044  # readable like any other file, not mkstemp's 0600


# ------------------------------------------------------------------ Pillow pictures and DOT batches


def _near(img: Image.Image, colour: tuple[int, ...], tol: int) -> int:
    """How many pixels are within ``tol`` of ``colour`` in every channel."""
    a = np.asarray(img.convert("RGB")).astype(int)
    return int((np.abs(a - np.array(colour[:3])).max(axis=2) <= tol).sum())


def test_winning_region_png_colours_each_cell_by_its_fraction(tmp_path: Path, won: SynthesisResult) -> None:
    """The Pillow picture uses the colours of plot_winning_region (matplotlib's own colour map
    computes them here), one cell's area per attacker cell of each fraction."""
    from matplotlib.colors import LinearSegmentedColormap

    from reachavoid.viz.raster import winning_region_png

    cmap = LinearSegmentedColormap.from_list("ad", ["#ef8a62", "#f7f7f7", "#67a9cf"])
    out = winning_region_png(won, tmp_path / "w.png")
    assert out.read_bytes()[:8] == PNG and no_temporaries(tmp_path)
    with Image.open(out) as im:
        img = im.convert("RGB")
    fractions = won.winning_mask().mean(axis=1)
    values, cells = np.unique(fractions, return_counts=True)
    assert len(values) >= 2  # else the check below compares nothing
    area = []
    for v, k in zip(values, cells):
        rgb = tuple(int(round(255 * c)) for c in cmap(float(v))[:3])
        area.append(_near(img, rgb, 2) / k)  # pixels per cell of this colour (the colour bar adds a few)
    assert min(area) > 0.7 * max(area), area


def test_trajectory_gif_draws_both_robots(tmp_path: Path, fake: FakeTrajectory, part: Partition,
                                          example1: Scenario) -> None:
    out = viz.animate_trajectory(fake, part, tmp_path / "t.gif", example1, fps=10)
    with Image.open(out) as im:
        n = im.n_frames
        assert n == len(fake.attacker_xy)  # one frame per sample (fewer than max_frames)
        first = im.convert("RGB")
        im.seek(n - 1)
        last = im.convert("RGB")
        assert im.info["duration"] >= 500  # the last frame is held
    red, blue = (214, 39, 40), (31, 119, 180)
    assert _near(last, red, 40) > _near(first, red, 40) > 0  # the attacker's trail grows
    assert _near(last, blue, 40) > 0


@needs_dot
def test_render_dots_writes_all_or_raises(automaton: Automaton, tmp_path: Path) -> None:
    src = viz.automaton_dot(automaton)
    paths = viz.render_dots([(src, tmp_path / "a.png"), (src, tmp_path / "b.svg")])
    assert paths[0].read_bytes()[:8] == PNG and "<svg" in paths[1].read_text()
    with pytest.raises(viz.RenderError, match="dot -Tpng failed"):
        viz.render_dots([(src, tmp_path / "c.png"), ("digraph { a -> }", tmp_path / "d.png")])
    assert not (tmp_path / "c.png").exists() and not (tmp_path / "d.png").exists()
    assert no_temporaries(tmp_path)


def test_trajectory_png_draws_both_paths(tmp_path: Path, fake: FakeTrajectory, part: Partition,
                                         example1: Scenario) -> None:
    from reachavoid.viz.still import trajectory_png

    out = trajectory_png(fake, part, tmp_path / "t.png", example1)
    assert out.read_bytes()[:8] == PNG and no_temporaries(tmp_path)
    with Image.open(out) as im:
        img = im.convert("RGB")
    red, blue, gold = (214, 39, 40), (31, 119, 180), (255, 204, 51)
    assert _near(img, red, 10) > 500 and _near(img, blue, 10) > 200  # lines, arrows, markers, legend
    assert _near(img, gold, 3) > 0.5 * _near(img, (244, 244, 244), 3) / (part.size - 1)  # the target cell
