"""Execute the example notebooks and export them to HTML.

``python -m reachavoid.cli.notebooks NOTEBOOK_DIR OUT_DIR`` runs every ``*.ipynb``
of NOTEBOOK_DIR with :mod:`nbclient` (kernel ``python3``, working directory
NOTEBOOK_DIR) and writes ``OUT_DIR/<name>.html`` (:class:`nbconvert.HTMLExporter`),
each atomically. It exits with status 1 and one line per failing notebook
(``notebooks: FAILED <name>: <error>``) if any fails.

The kernel is the Python that runs this module: the ``python3`` kernel spec is
looked up only in this interpreter's own prefix (``<sys.prefix>/share/jupyter/
kernels``, or ipykernel's built-in spec), whose command ``python`` jupyter_client
replaces by :data:`sys.executable`. Run it with the venv's python
(``.venv/bin/python -m reachavoid.cli.notebooks``) and the notebooks run in the venv,
whatever kernel specs the user has installed elsewhere.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "KERNEL",
    "NotebookRun",
    "execute_notebook",
    "kernel_manager",
    "main",
    "run_all",
    "to_html",
]

#: Name of the kernel spec the notebooks run with.
KERNEL = "python3"
#: Seconds a single cell may run.
CELL_TIMEOUT = 300


@dataclass(frozen=True)
class NotebookRun:
    """The outcome of one notebook: ``error`` is None on success."""

    name: str
    seconds: float
    html: Path | None
    error: str | None


def kernel_manager(socket_dir: str | os.PathLike[str]) -> Any:
    """A kernel manager for :data:`KERNEL` as installed in this interpreter's prefix.

    Kernel specs elsewhere (``~/.local/share/jupyter``, ``JUPYTER_PATH``) are
    ignored, so that the notebooks run in the interpreter that runs this module.
    The kernel talks over local (IPC) sockets created in ``socket_dir``, not over TCP.
    """
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager

    ksm = KernelSpecManager(kernel_dirs=[os.path.join(sys.prefix, "share", "jupyter", "kernels")])
    spec = ksm.get_kernel_spec(KERNEL)  # falls back to ipykernel's built-in spec
    cmd = spec.argv[0] if spec.argv else ""
    generic = {
        "python",
        f"python{sys.version_info[0]}",
        "python{}.{}".format(*sys.version_info[:2]),
    }
    if cmd not in generic and os.path.abspath(cmd) != os.path.abspath(sys.executable):
        raise RuntimeError(
            f"kernel spec {KERNEL!r} in {spec.resource_dir} runs {cmd!r}, "
            f"not this interpreter ({sys.executable})"
        )
    return AsyncKernelManager(
        kernel_name=KERNEL,
        kernel_spec_manager=ksm,
        transport="ipc",
        ip=os.path.join(os.fspath(socket_dir), "kernel"),
    )


def execute_notebook(path: str | os.PathLike[str], timeout: int = CELL_TIMEOUT) -> Any:
    """Execute a notebook in its own directory and return the executed ``NotebookNode``.

    Raises nbclient's ``CellExecutionError`` when a cell fails.
    """
    import nbformat
    from nbclient import NotebookClient

    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    with tempfile.TemporaryDirectory(prefix="reachavoid-kernel-") as sockets:
        client = NotebookClient(
            nb,
            km=kernel_manager(sockets),
            kernel_name=KERNEL,
            timeout=timeout,
            resources={"metadata": {"path": str(path.parent.resolve())}},
        )
        client.execute(cleanup_kc=True)  # we made the kernel manager: shut the kernel down
    return nb


def to_html(nb: Any) -> str:
    """An executed notebook as a standalone HTML page."""
    from nbconvert import HTMLExporter

    body, _ = HTMLExporter().from_notebook_node(nb)
    return body


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        mask = os.umask(0o022)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _one_line(exc: BaseException) -> str:
    """A short description of a failure: the cell's exception name and message."""
    ename = getattr(exc, "ename", None)
    evalue = getattr(exc, "evalue", None)
    text = f"{ename}: {evalue}" if ename else f"{type(exc).__name__}: {exc}"
    lines = [x.strip() for x in text.strip().splitlines() if x.strip()]
    return lines[0] if lines else type(exc).__name__


def run_all(
    notebook_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str]
) -> list[NotebookRun]:
    """Execute every notebook of ``notebook_dir`` (sorted by name); write HTML into ``out_dir``."""
    nb_dir, out = Path(notebook_dir), Path(out_dir)
    paths = sorted(nb_dir.glob("*.ipynb"))
    if not paths:
        raise FileNotFoundError(f"no notebooks (*.ipynb) in {nb_dir}")
    runs = []
    for p in paths:
        t0 = time.perf_counter()
        try:
            nb = execute_notebook(p)
            html = out / f"{p.stem}.html"
            _write_atomic(html, to_html(nb))
            runs.append(NotebookRun(p.name, time.perf_counter() - t0, html, None))
        except Exception as exc:  # report every notebook, not only the first failure
            runs.append(NotebookRun(p.name, time.perf_counter() - t0, None, _one_line(exc)))
    return runs


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m reachavoid.cli.notebooks",
        description="Execute every notebook of NOTEBOOK_DIR and write HTML to OUT_DIR.",
    )
    parser.add_argument("notebook_dir")
    parser.add_argument("out_dir")
    args = parser.parse_args(argv)
    try:
        runs = run_all(args.notebook_dir, args.out_dir)
    except (FileNotFoundError, RuntimeError) as exc:
        print(f"notebooks: error: {exc}", file=sys.stderr)
        return 2
    failed = [r for r in runs if r.error is not None]
    for r in runs:
        if r.error is None:
            print(f"notebooks: ok {r.name} ({r.seconds:.1f} s) -> {r.html}")
    for r in failed:
        print(f"notebooks: FAILED {r.name}: {r.error}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
