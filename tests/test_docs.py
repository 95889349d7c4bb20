"""The API reference builds (pdoc, warnings are errors): every public module imports cleanly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_make_docs_builds_without_warnings(tmp_path: Path) -> None:
    run = subprocess.run([sys.executable, "-W", "error", str(ROOT / "scripts" / "build_docs.py"),
                          str(tmp_path)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "Warning" not in run.stderr, run.stderr[-3000:]
    page = (tmp_path / "reachavoid" / "export.html").read_text()
    assert "load_strategy" in page and "SavedStrategy" in page
    assert (tmp_path / "index.html").exists()
    pages = {p.relative_to(tmp_path).with_suffix("").as_posix().replace("/", ".")
             for p in tmp_path.rglob("*.html")}
    assert {"reachavoid.export", "reachavoid.nearest", "reachavoid.viz.counter",
            "reachavoid.simulate", "reachavoid.cli"} <= pages  # every public module is imported
