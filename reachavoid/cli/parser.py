"""Command line: ``reachavoid games|synth|query|matrix|simulate|export|view SPEC [options]``, ``reachavoid next DIR``,
``reachavoid sweep SWEEP``.

Bad input (a malformed spec, an unknown cell or option) prints one line
``reachavoid: error: ...`` and exits with status 2. A command's outputs are
staged (:mod:`reachavoid.common.staging`): ``--out`` is checked before any solving and
holds this run's files only when all are written. Ctrl-C, SIGTERM and
``--max-time`` stop any command but ``sweep`` within a second (:mod:`reachavoid.common.abort`:
exit 130, or 2 for the deadline), leaving ``--out`` as it was.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from typing import NoReturn

from reachavoid.cli import games, matrix, next_move, query, simulate, synth
from reachavoid.common.errors import ReachAvoidError, SpecError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise SpecError(f"{message} (see '{self.prog} --help')", source="<command line>")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="reachavoid", description="Symbolic motion planning for the reach-avoid game.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in (games, synth, query, matrix, simulate, next_move):  # one module per command
        command.add(sub)

    from reachavoid.cli.export import add_parser as add_export
    from reachavoid.cli.shared import semantic_options

    add_export(sub, semantic_options)
    from reachavoid.cli.sweep import add_parser as add_sweep  # dask only inside the command
    from reachavoid.view.server import add_parser as add_view  # starlette only inside the command

    add_sweep(sub)
    add_view(sub)
    from reachavoid.overrides import add_set_option

    for name in ("games", "synth", "query", "matrix", "simulate", "export", "view"):  # every command that takes a SPEC
        add_set_option(sub.choices[name])
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input)."""
    from reachavoid.common.timing import Clock

    clock = Clock()
    t_main = time.perf_counter()
    try:
        t0 = time.perf_counter()
        parser = _parser()
        clock.add("imports", time.perf_counter() - t0)  # the parser imports what its choices need
        args = parser.parse_args(argv)
        args.clock = clock
        from reachavoid.common import progress

        if args.command in ("sweep", "view"):  # their own Ctrl-C handling (sweep keeps settled cases)
            with progress.shown(True):
                return int(args.func(args))
        from reachavoid.common.abort import guarded
        from reachavoid.common.timing import process_age

        # --max-time counts from the process's start (in-process callers: from main's)
        elapsed = process_age() if argv is None else time.perf_counter() - t_main
        quiet = getattr(args, "quiet", False) or getattr(args, "json", False)
        with guarded(getattr(args, "max_time", None), elapsed), progress.shown(quiet):
            return int(args.func(args))
    except SpecError as exc:
        print(f"reachavoid: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print("reachavoid: error: out of memory (MemoryError) although the estimate fit the limit; "
              "use a smaller arena, or a lower --max-memory to be refused up front", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"reachavoid: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except ReachAvoidError as exc:
        print(f"reachavoid: internal error ({type(exc).__name__}): {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("reachavoid: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
