"""The package's layout: no import circle, data flows one way, and the generated docs are current.

The rules and the layers are those of ``scripts/architecture.py`` (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("architecture", ROOT / "scripts" / "architecture.py")
assert _spec is not None and _spec.loader is not None
arch = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(arch)


def test_no_import_circle_and_no_upward_import():
    graph = arch.imports(arch.modules())
    assert arch.breaches(graph) == []


def test_the_check_finds_a_circle_and_an_upward_import():
    """The check can fail: a made-up graph with the three faults reports each."""
    graph = {"reachavoid.common.errors": {"reachavoid.grid.model.scenario", "reachavoid.common.nosuch"},
             "reachavoid.grid.model.scenario": {"reachavoid.common.errors"}}
    found = arch.breaches(graph)
    assert "missing module: reachavoid.common.errors imports reachavoid.common.nosuch" in found
    assert any(f.startswith("import circle") for f in found)
    assert any(f.startswith("upward import: reachavoid.common.errors") for f in found)


def test_each_game_has_its_stage_packages():
    """The file list shows each game's stages: grid/ and teams/ have all five, continuous/ has no check."""
    pkg = ROOT / "reachavoid"
    for game, stages in (("grid", arch.STAGES), ("teams", arch.STAGES),
                         ("continuous", ("model", "solve", "control", "report"))):
        assert sorted(p.name for p in (pkg / game).iterdir() if p.is_dir() and p.name != "__pycache__") == sorted(stages)
    assert not [p.name for p in pkg.glob("*.py") if p.name not in ("__init__.py", "specfile.py", "overrides.py")]


def test_module_table_of_the_docs_is_current():
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    block = text.split(arch.BEGIN)[1].split(arch.END)[0]
    assert block.strip() == arch.table(arch.modules()).strip(), "run `python scripts/architecture.py --write`"


def test_the_script_exits_zero_on_the_package():
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "architecture.py")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_public_api_is_documented_and_resolves():
    """Every name of ``reachavoid.__all__`` resolves and is listed on docs/api.md."""
    import reachavoid

    text = (ROOT / "docs" / "api.md").read_text()
    for name in reachavoid.__all__:
        assert getattr(reachavoid, name) is not None
        assert f"`{name}`" in text, name
