"""``synth``'s value outputs for the grid game: values.npz, values.png and summary.json's ``values``.

The values are :func:`reachavoid.grid.solve.values.grid_values` (rounds; docs/SEMANTICS.md,
"Values"). summary.json's ``values`` holds, for the spec's initial cells, the
guarantee of the side that wins from them:

- realizable: ``defender_rounds``, the rounds within which the defender, from its
  best initial cell against each attacker start, captures against every attacker
  (the largest over the attacker starts; ``null`` with ``"holds_forever": true``
  under ``reach-avoid``);
- otherwise ``attacker_rounds``: from its best start winning against every
  defender start, the rounds within which the attacker stands on the target
  (``null`` and ``holds_forever`` when its win is evasion).

Only writes (through :mod:`reachavoid.common.staging`); it solves nothing.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.common.errors import SizeLimitError

__all__ = ["write_grid_values", "start_values", "value_lines", "save_npz"]


def save_npz(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``arrays`` as a compressed .npz atomically (:func:`reachavoid.common.staging.atomic_file`)."""
    from reachavoid.common.staging import atomic_file

    buf = io.BytesIO()
    np.savez_compressed(buf, allow_pickle=False, **arrays)
    return atomic_file(path, lambda tmp: tmp.write_bytes(buf.getvalue()))


def _rounds(x: float) -> dict[str, Any]:
    return {"rounds": None if math.isinf(x) else int(x), "holds_forever": math.isinf(x)}


def start_values(res: Any, val: Any) -> dict[str, Any]:
    """summary.json's ``values`` for the spec's initial cells (module docstring)."""
    ab = res.spec.abstraction
    a0, d0 = np.array(ab.initial("attacker")), np.array(ab.initial("defender"))
    dt = val.defender[np.ix_(a0, d0)]  # nan where the attacker wins
    if res.realizable:
        best = np.nanmin(dt, axis=1)  # each attacker start: the defender's best start
        return {"side": "defender", "unit": "rounds", **_rounds(float(best.max()))}
    lost = np.isnan(dt).all(axis=1)  # attacker starts that beat every defender start
    at = val.attacker[np.ix_(a0[lost], d0)].max(axis=1)  # against every defender start
    return {"side": "attacker", "unit": "rounds", **_rounds(float(at.min()))}


def value_lines(data: dict[str, Any]) -> list[str]:
    """The screen line of summary.json's ``values`` (none when they were not computed)."""
    v = data.get("values")
    if not v:
        return []
    if v["side"] == "defender":
        what = "holds forever (safety: no capture promised)" if v["holds_forever"] else \
            f"captures within {v['rounds']} rounds"
        return [f"  value: from the initial cells the defender {what} (values.npz)"]
    what = "evades forever (no capture ever)" if v["holds_forever"] else \
        f"stands on the target within {v['rounds']} rounds"
    return [f"  value: from its best initial cell the attacker {what} (values.npz)"]


def write_grid_values(res: Any, out: Path, note: Any, figures: bool) -> dict[str, Any] | None:
    """values.npz (and values.png with ``figures``) into ``out``; summary.json's ``values``
    (None when they are not computed: ``note`` records why)."""
    from reachavoid.grid.report.limits import REGION_LIMIT
    from reachavoid.grid.solve.values import grid_values

    try:
        val = grid_values(res)
    except SizeLimitError as exc:
        note("values", None, str(exc))
        note("values_png", None, str(exc))
        return None
    note("values", save_npz(out / "values.npz", val.to_arrays()))
    size = res.spec.abstraction.partition.size
    if not figures:
        note("values_png", None, "figures were not asked for (--no-figures)")
    elif size > REGION_LIMIT:
        note("values_png", None, f"{size} cells: the picture is drawn up to {REGION_LIMIT} cells")
    else:
        from reachavoid.viz.values import grid_values_png

        note("values_png", grid_values_png(res, val, out / "values.png"))
    return start_values(res, val)
