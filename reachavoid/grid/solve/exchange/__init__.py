"""Exchange with other GR(1) synthesizers: ``reachavoid export SPEC --format FORMAT``.

The grid game (docs/SEMANTICS.md) is written once as formulas
(:mod:`reachavoid.grid.solve.exchange.game`) and printed in each tool's syntax:

- ``slugs``: slugs' structured format (:mod:`reachavoid.grid.solve.exchange.slugs`);
- ``gr1c``: gr1c's ``.spc``, which gr1py also reads (:mod:`reachavoid.grid.solve.exchange.gr1c`);
- ``tulip``: a Python module defining a TuLiP ``GRSpec`` (:mod:`reachavoid.grid.solve.exchange.tulip`);
- ``spectra``: Spectra's language (:mod:`reachavoid.grid.solve.exchange.spectra`).

docs/exchange.md gives the encoding and each tool's reading of it.
"""

from __future__ import annotations

from collections.abc import Callable

from reachavoid.grid.model.scenario import Scenario

__all__ = ["FORMATS", "SUFFIX", "export_text"]

#: Format name -> the usual file suffix.
SUFFIX = {"slugs": ".structuredslugs", "gr1c": ".spc", "tulip": ".py", "spectra": ".spectra"}
FORMATS = tuple(SUFFIX)


def _writer(fmt: str) -> Callable:
    if fmt == "slugs":
        from reachavoid.grid.solve.exchange.slugs import write_slugs

        return write_slugs
    if fmt == "gr1c":
        from reachavoid.grid.solve.exchange.gr1c import write_gr1c

        return write_gr1c
    if fmt == "tulip":
        from reachavoid.grid.solve.exchange.tulip import write_tulip

        return write_tulip
    from reachavoid.grid.solve.exchange.spectra import write_spectra

    return write_spectra


def export_text(scenario: Scenario, fmt: str) -> str:
    """The scenario's game as a spec for ``fmt`` (one of :data:`FORMATS`)."""
    from reachavoid.common.errors import SpecError
    from reachavoid.grid.solve.exchange.game import export_game

    if fmt not in SUFFIX:
        raise SpecError(f"unknown format {fmt!r}; valid: {', '.join(FORMATS)}", field="format")
    return _writer(fmt)(export_game(scenario))
