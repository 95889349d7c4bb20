"""The value outputs of the robots' game: values.npz, values.png, and the values of ``query``.

``synth`` computes the values (:mod:`reachavoid.continuous.solve.values`) on the sample
grids of its two region slices, and writes them as values.npz next to the region
pictures: per slice ``<slice>_time`` (seconds; ``inf`` holds forever, ``nan`` no
claim or outside the free space), ``<slice>_slack``, ``<slice>_certificate`` (index
into ``certificates``), ``<slice>_code`` (the verdict), ``<slice>_fixed`` and the
axes ``xs``, ``ys``; values.png draws the times (:func:`reachavoid.viz.values.plot_value_slices`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from reachavoid.continuous.solve.values import CERTIFICATES, pair_values

__all__ = ["slice_values", "write_values", "value_json", "value_text", "start_value"]


def slice_values(res: Any, fixed: tuple[float, float], moving: str, samples: int | None = None) -> dict[str, Any]:
    """One slice's verdicts and values on the grid of :func:`reachavoid.viz.continuous_region.region_slice`
    (``code`` is that function's array: NaN outside the free space)."""
    from reachavoid.viz.continuous_region import SAMPLES

    n = SAMPLES if samples is None else samples
    xmin, ymin = np.min(res.scenario.domain, axis=0)
    xmax, ymax = np.max(res.scenario.domain, axis=0)
    xs, ys = np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n)
    gx, gy = np.meshgrid(xs, ys)
    fx, fy = np.full_like(gx, fixed[0]), np.full_like(gy, fixed[1])
    args = (fx, fy, gx, gy) if moving == "defender" else (gx, gy, fx, fy)
    val = pair_values(res, *args)
    free = res.in_free_space(gx, gy)
    return {"xs": xs, "ys": ys, "fixed": fixed, "moving": moving,
            "code": np.where(free, val.code.astype(float), np.nan),
            "time": np.where(free, val.time, np.nan), "slack": np.where(free, val.slack, np.nan),
            "how": np.where(free, val.how, 0).astype(np.int8)}


def write_values(res: Any, slices: list[dict[str, Any]], folder: Path, figures: bool) -> dict[str, str]:
    """values.npz (always) and values.png (with ``figures``); summary.json's ``outputs`` entries."""
    from reachavoid.grid.report.values import save_npz

    arrays: dict[str, np.ndarray] = {"xs": slices[0]["xs"], "ys": slices[0]["ys"],
                                     "certificates": np.asarray(CERTIFICATES)}
    for sl in slices:
        key = f"{sl['moving']}_slice"
        arrays.update({f"{key}_time": sl["time"], f"{key}_slack": sl["slack"], f"{key}_certificate": sl["how"],
                       f"{key}_code": sl["code"], f"{key}_fixed": np.asarray(sl["fixed"], float)})
    save_npz(folder / "values.npz", arrays)
    out = {"values": "values.npz"}
    if figures:
        from reachavoid.viz.values import plot_value_slices

        plot_value_slices(res, slices, folder / "values.png")
        out["values_png"] = "values.png"
    else:
        out["values_png"] = "not written: figures were not asked for (--no-figures)"
    return out


def value_json(time: float, slack: float, how: int) -> dict[str, Any]:
    """One pair's value, JSON-ready: ``time`` in seconds (``null`` when it holds forever or there is
    no claim), ``holds_forever``, ``slack`` (``null`` without a claim) and ``certificate``."""
    return {"certificate": CERTIFICATES[int(how)],
            "time": None if not math.isfinite(time) else float(time),
            "holds_forever": bool(math.isinf(time)),
            "slack": None if math.isnan(slack) else float(slack)}


def start_value(res: Any) -> dict[str, Any] | None:
    """summary.json's ``value``: the value at the spec's start points (None for start regions)."""
    sc = res.scenario
    pts = (sc.attacker, sc.defender)
    if not all(len(p) == 2 and isinstance(p[0], float) for p in pts):
        return None
    v = pair_values(res, *sc.attacker, *sc.defender)
    return value_json(float(v.time), float(v.slack), int(v.how))


def value_text(v: dict[str, Any]) -> str:
    """One screen line's text for :func:`value_json`'s dict."""
    how = v["certificate"]
    if how == "none":
        return "no claim"
    if how == "escape":
        return f"the attacker enters the target by t = {v['time']:.4g} s (escape, slack {v['slack']:.4g})"
    if v["holds_forever"]:
        who = "the defenders hold" if how == "team" else "the defender holds"
        return f"{who} forever ({how}; no capture time promised, slack {v['slack']:.4g})"
    return f"the defender captures by t = {v['time']:.4g} s ({how}, slack {v['slack']:.4g})"
