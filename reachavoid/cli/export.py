"""``reachavoid export SPEC --format slugs|gr1c|tulip|spectra [--out FILE]``: the command."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from reachavoid.grid.solve.exchange import FORMATS

__all__ = ["add_parser"]


def add_parser(sub: Any, semantic_options: Any) -> None:
    """Add the ``export`` subcommand (``semantic_options`` adds the CLI's --objective etc.)."""
    e = sub.add_parser("export", help="write the grid game as a spec for slugs, gr1c, TuLiP or Spectra")
    e.add_argument("spec", help="a grid or polygon-cell spec file, e.g. specs/example1.py")
    e.add_argument("--format", required=True, choices=FORMATS, help="the tool: %(choices)s")
    e.add_argument("--out", metavar="FILE", help="write the spec here (default: print it)")
    semantic_options(e)
    e.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    """Write (or print) the exported spec; bad input is a SpecError (exit 2)."""
    from reachavoid.cli.shared import grid_scenario as _scenario
    from reachavoid.common.errors import SizeLimitError, SpecError
    from reachavoid.grid.solve.exchange import export_text

    sc = _scenario(args)
    if args.out is None:
        sys.stdout.write(_text(sc, args, export_text, SpecError, SizeLimitError))
        return 0
    from reachavoid.common.staging import output_file

    with output_file(args.out) as st:
        text = _text(sc, args, export_text, SpecError, SizeLimitError)
        st.path.write_text(text)
    print(f"wrote the {args.format} spec of {sc.name} ({text.count(chr(10))} lines) to {st.out}")
    return 0


def _text(sc: Any, args: argparse.Namespace, export_text: Any, spec_error: Any, size_error: Any) -> str:
    try:
        return export_text(sc, args.format)
    except spec_error as exc:
        raise exc.located(args.spec) from None
    except size_error as exc:
        raise spec_error(str(exc), source=args.spec) from None
