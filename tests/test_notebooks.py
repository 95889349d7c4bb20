"""The example notebooks: stored without outputs, and they run from top to bottom.

Each notebook is executed with nbclient through :mod:`reachavoid.cli.notebooks` (the
same path as ``make notebooks``), in the kernel of the interpreter running the
tests, and exported to HTML. The runner's command line is checked on two tiny
notebooks, one of which fails.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook
from scenarios import some_slow

from reachavoid.cli import notebooks

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXPECTED = {"example1.ipynb", "semantics.ipynb", "custom_arena.ipynb"}


def tiny(path: Path, *sources: str) -> Path:
    nb = new_notebook(cells=[new_markdown_cell("# tiny")] + [new_code_cell(s) for s in sources])
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nbformat.write(nb, path)
    return path


def test_the_three_notebooks_are_there() -> None:
    assert EXPECTED <= {p.name for p in NOTEBOOKS}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_stored_without_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == notebooks.KERNEL
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert (
        sum(c.cell_type == "markdown" for c in nb.cells) >= len(code) / 2
    )  # a story, not a script


def test_kernel_is_this_interpreter(tmp_path: Path) -> None:
    nb = notebooks.execute_notebook(
        tiny(tmp_path / "probe.ipynb", "import sys, os\nprint(sys.executable)\nprint(os.getcwd())")
    )
    printed = nb.cells[1].outputs[0]["text"].split()
    assert printed[0] == sys.executable
    assert Path(printed[1]).resolve() == tmp_path.resolve()  # runs in the notebook's directory
    assert list(tmp_path.iterdir()) == [tmp_path / "probe.ipynb"]  # no kernel sockets left here


@pytest.mark.parametrize("path", some_slow(sorted(NOTEBOOKS, key=lambda p: p.stem != "example1"), 1),
                         ids=lambda p: p.stem)
def test_notebook_runs(path: Path) -> None:
    nb = notebooks.execute_notebook(path)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert not [o for o in outputs if o.output_type == "stream" and o.name == "stderr"]
    images = [
        o for o in outputs if "image/png" in o.get("data", {}) or "image/gif" in o.get("data", {})
    ]
    assert len(images) >= 3  # the figures are shown, not only computed
    html = notebooks.to_html(nb)
    assert html.lstrip().lower().startswith("<!doctype html") and "data:image/png;base64" in html


def test_cli_reports_each_failure_on_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src, out = tmp_path / "nbs", tmp_path / "html"
    src.mkdir()
    tiny(src / "good.ipynb", "x = 1 + 1\nx")
    tiny(src / "bad.ipynb", "1 / 0")
    assert notebooks.main([str(src), str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["notebooks: FAILED bad.ipynb: ZeroDivisionError: division by zero"]
    assert [p.name for p in out.iterdir()] == ["good.html"]  # written atomically: no temporaries


def test_cli_without_notebooks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert notebooks.main([str(tmp_path), str(tmp_path / "out")]) == 2
    assert "no notebooks" in capsys.readouterr().err
