"""The docs cannot rot: the site builds strictly, the API reference builds, every example runs.

The rule for examples, in README.md and docs/*.md (also stated in docs/getting-started.md):

- a fenced block marked ```` ```python ```` is run as a script, from a copy of the
  repository in which Example 1 has been synthesized (``build/example1/``);
- a fenced block marked ```` ```sh ```` is run line by line with bash, in a fresh copy of
  that repository whose ``.venv/bin`` holds ``python`` and ``reachavoid`` wrappers of
  this interpreter (and an ``activate`` script), so ``reachavoid ...``,
  ``.venv/bin/reachavoid ...``, ``source .venv/bin/activate`` and ``make X`` run as
  written (make sees ``.venv/.installed``, so it does not set up). Every line must exit
  0, or N when its comment says ``# exit status N``. A line whose comment says ``not run
  by tests/test_docs.py`` is skipped; only ``make test`` may say so (it is this suite);
- any other block (```` ```text ````, or no language) is shown and not run.

The site: ``mkdocs build --strict`` (broken links and anchors are errors, mkdocs.yml's
``validation``), then pdoc into ``api/`` inside it, as ``make docs`` does. The sh
blocks are marked slow (``make test-all``); the rest is in the fast suite.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXEMPT = "not run by tests/test_docs.py"
STATUS = re.compile(r"#\s*exit status (\d+)")
FENCE = re.compile(r"^```(\S*)\s*$")
IGNORE = shutil.ignore_patterns(".git", "build", ".venv", "__pycache__", ".mypy_cache",
                                ".ruff_cache", "*.egg-info", ".pytest_cache", ".hypothesis")


@dataclass(frozen=True)
class Block:
    """One fenced block: its page, the line of its opening fence, its language and text."""

    page: Path
    line: int
    lang: str
    text: str

    @property
    def id(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a Markdown page (fences at the start of a line)."""
    found: list[Block] = []
    lang, start, body = None, 0, []
    for number, line in enumerate(page.read_text().splitlines(), 1):
        if lang is None:
            m = FENCE.match(line)
            if m:
                lang, start, body = m.group(1), number, []
        elif line.rstrip() == "```":
            found.append(Block(page, start, lang, "\n".join(body) + "\n"))
            lang = None
        else:
            body.append(line)
    assert lang is None, f"{page}: the block opened on line {start} is not closed"
    return found




def commands(block: Block) -> list[tuple[str, int]]:
    """The command lines of an sh block with their expected exit status (exempt lines left out)."""
    out = []
    for line in block.text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if EXEMPT in line:
            assert line.split("#")[0].strip() == "make test", f"{block.id}: only `make test` may be exempt"
            continue
        m = STATUS.search(line)
        out.append((line, int(m.group(1)) if m else 0))
    return out


ALL = [b for page in PAGES for b in blocks(page)]
SH = [b for b in ALL if b.lang == "sh" and commands(b)]
PY = [b for b in ALL if b.lang == "python"]


def _fake_venv(repo: Path) -> None:
    """``.venv/bin/{python,reachavoid,activate}`` running this interpreter, and make's stamp."""
    bin_ = repo / ".venv" / "bin"
    bin_.mkdir(parents=True)
    wrappers = {"python": f'exec "{sys.executable}" "$@"\n',
                "reachavoid": f'exec "{sys.executable}" -m reachavoid.cli "$@"\n'}
    for name, body in wrappers.items():
        (bin_ / name).write_text("#!/bin/sh\n" + body)
        (bin_ / name).chmod(0o755)
    (bin_ / "activate").write_text(f'export PATH="{bin_}:$PATH"\n')
    (repo / ".venv" / ".installed").touch()


def _env(repo: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(repo), MPLBACKEND="Agg")
    env.pop("HYPOTHESIS_PROFILE", None)
    return env


@pytest.fixture(scope="module")
def seeded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the repository with a fake .venv and Example 1 synthesized into build/example1."""
    repo = tmp_path_factory.mktemp("docs") / "repo"
    shutil.copytree(ROOT, repo, ignore=IGNORE)
    _fake_venv(repo)
    run = subprocess.run([sys.executable, "-m", "reachavoid.cli", "synth", "specs/example1.py",
                          "--quiet", "--no-figures"], cwd=repo, env=_env(repo),
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (repo / "build" / "example1" / "strategy_nearest.json").exists()
    return repo


def test_examples_are_found() -> None:
    """The parser sees the examples (so that the tests below cannot pass on nothing)."""
    ids = {b.id for b in SH}
    assert "README.md" in {i.split(":")[0] for i in ids} and len(SH) >= 15 and len(PY) >= 6
    readme = next(b for b in SH if b.page.name == "README.md")
    assert [c for c, _ in commands(readme)] == [readme.text.splitlines()[0]]  # make synth; make test exempt
    assert readme.text.splitlines()[0].startswith("make synth SPEC=example1 ")
    assert any(status == 2 for b in SH for _, status in commands(b))
    for b in ALL:
        assert b.lang not in {"bash", "shell", "console", "shell-session", "py"}, (
            f"{b.id}: mark a block sh, python or text (see the rule at the top of tests/test_docs.py)")


@pytest.mark.parametrize("block", PY, ids=lambda b: b.id)
def test_python_block_runs(block: Block, seeded: Path, tmp_path: Path) -> None:
    script = tmp_path / "example.py"
    script.write_text(block.text)
    run = subprocess.run([sys.executable, str(script)], cwd=seeded, env=_env(seeded),
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"{block.id}\n{run.stdout[-2000:]}\n{run.stderr[-3000:]}"


@pytest.mark.slow
@pytest.mark.parametrize("block", SH, ids=lambda b: b.id)
def test_shell_block_runs(block: Block, seeded: Path, tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    shutil.copytree(seeded, repo, symlinks=True)
    (repo / ".venv" / "bin" / "activate").write_text(f'export PATH="{repo / ".venv" / "bin"}:$PATH"\n')
    (repo / ".venv" / ".installed").touch()
    env = _env(repo)
    env["PATH"] = f"{repo / '.venv' / 'bin'}:{env['PATH']}"
    for line, status in commands(block):
        run = subprocess.run(["bash", "-c", line], cwd=repo, env=env, capture_output=True,
                             text=True, timeout=600)
        assert run.returncode == status, (
            f"{block.id}: `{line}` exited {run.returncode}, not {status}\n"
            f"{run.stdout[-2000:]}\n{run.stderr[-3000:]}")
        if status == 2:
            assert run.stderr.startswith("reachavoid: error: ") and run.stderr.count("\n") == 1, run.stderr


def test_readme_links_resolve() -> None:
    """README's relative links and images name files that exist (the site checks its own)."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    assert targets
    missing = [t for t in targets if "://" not in t and not (ROOT / t).exists()]
    assert not missing, missing


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess, subprocess.CompletedProcess]:
    """The site as ``make docs`` builds it: mkdocs --strict, then pdoc into api/.

    Not ``-q``: it silences mkdocs's warnings, and strict mode then counts none of them
    (test_strict_build_rejects_a_broken_anchor fails with it).
    """
    out = tmp_path_factory.mktemp("site") / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    mk = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                        capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    api = subprocess.run([sys.executable, "-W", "error", str(ROOT / "scripts" / "build_docs.py"),
                          str(out / "api")], capture_output=True, text=True, cwd=ROOT, timeout=300)
    return out, mk, api


@pytest.mark.slow
def test_site_builds_strict(site) -> None:
    out, mk, _ = site
    assert mk.returncode == 0, mk.stdout[-2000:] + mk.stderr[-3000:]
    pages = {p.name for p in out.glob("*.html")}
    assert {"index.html", "getting-started.html", "SEMANTICS.html", "ARCHITECTURE.html",
            "RESOURCES.html", "performance.html", "api.html"} <= pages


@pytest.mark.slow
def test_strict_build_rejects_a_broken_anchor(tmp_path: Path) -> None:
    """The negative control: the same configuration fails on a link to a missing heading."""
    shutil.copytree(ROOT / "docs", tmp_path / "docs")
    shutil.copy(ROOT / "mkdocs.yml", tmp_path / "mkdocs.yml")
    page = tmp_path / "docs" / "index.md"
    page.write_text(page.read_text() + "\n[nowhere](grid-game.md#no-such-heading)\n")
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d",
                          str(tmp_path / "site")], capture_output=True, text=True, cwd=tmp_path,
                         env=dict(os.environ, NO_MKDOCS_2_WARNING="1"), timeout=300)
    assert run.returncode != 0 and "no-such-heading" in run.stdout + run.stderr


@pytest.mark.slow
def test_make_docs_builds_without_warnings(site) -> None:
    """The API reference (pdoc, warnings are errors): every public module imports cleanly."""
    out, _, run = site
    api = out / "api"
    assert run.returncode == 0, run.stderr[-3000:]
    assert "Warning" not in run.stderr, run.stderr[-3000:]
    page = (api / "reachavoid" / "grid" / "control" / "export.html").read_text()
    assert "load_strategy" in page and "SavedStrategy" in page
    assert (api / "index.html").exists()
    pages = {p.relative_to(api).with_suffix("").as_posix().replace("/", ".")
             for p in api.rglob("*.html")}
    assert {"reachavoid.grid.control.export", "reachavoid.grid.solve.nearest", "reachavoid.viz.counter",
            "reachavoid.grid.control.simulate", "reachavoid.cli"} <= pages  # every public module is imported


@pytest.mark.slow
def test_site_links_into_the_api_reference_resolve(site) -> None:
    """The site's raw links into api/ (which mkdocs does not check) name pdoc's pages."""
    out, mk, api = site
    assert mk.returncode == 0 and api.returncode == 0
    hrefs = re.findall(r'href="(api/[^"#]+)"', (out / "api.html").read_text())
    assert "api/index.html" in hrefs
    missing = [h for h in hrefs if not (out / h).exists()]
    assert not missing, missing
