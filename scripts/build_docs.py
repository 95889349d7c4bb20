"""Build the API reference from the docstrings with pdoc: ``make docs`` -> build/site/api/index.html.

Every public module of the package (no leading underscore) is documented; a
warning (a name in ``__all__`` that does not resolve, a module that fails to
import) fails the build.
"""

from __future__ import annotations

import pkgutil
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def public_modules() -> list[str]:
    """``reachavoid`` and its public submodules, sorted."""
    sys.path.insert(0, str(ROOT))
    import importlib

    import reachavoid

    names = ["reachavoid"]
    for info in pkgutil.walk_packages(reachavoid.__path__, "reachavoid."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    # pdoc walks a package without ``__all__`` itself: its submodules are not named again
    walked = {n for n in names if n != "reachavoid" and not hasattr(importlib.import_module(n), "__all__")}
    return sorted(n for n in names if not any(n.startswith(w + ".") for w in walked))


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else ROOT / "build" / "site" / "api"
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="numpy", show_source=False, search=True)
    import reachavoid

    for name in reachavoid.__all__:  # the lazily imported names (reachavoid._LAZY), for pdoc to see
        setattr(reachavoid, name, getattr(reachavoid, name))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pdoc.pdoc(*public_modules(), output_directory=out)
    print(f"docs: {out / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
