"""What every game model of the viewer shares: the region codes and the checks of request values.

The codes are the continuous game's (:mod:`reachavoid.continuous.solve.verdict`): 0 no claim,
1 certified defender, 2 certified attacker, so that one legend serves every game, with the
colours and labels of the region pictures.
"""

from __future__ import annotations

import math
from typing import Any

from reachavoid.common.errors import SpecError
from reachavoid.continuous.solve.verdict import ATTACKER, DEFENDER, NAMES, UNKNOWN

__all__ = ["UNKNOWN", "DEFENDER", "ATTACKER", "NAMES", "LEGEND", "RequestError", "point", "number",
           "text", "toward"]


def _legend() -> list[dict[str, Any]]:
    from reachavoid.viz._light import ATTACKER as A_COLOUR
    from reachavoid.viz._light import DEFENDER as D_COLOUR
    from reachavoid.viz._light import OBSTACLE, TARGET, TARGET_EDGE
    from reachavoid.viz.continuous_region import CLASS_COLOURS, CLASS_LABELS

    return [{"code": k, "label": CLASS_LABELS[k], "colour": CLASS_COLOURS[k]} for k in (DEFENDER, ATTACKER, UNKNOWN)] \
        + [{"code": None, "label": n, "colour": c} for n, c in (("attacker", A_COLOUR), ("defender", D_COLOUR),
                                                                ("target", TARGET), ("target edge", TARGET_EDGE),
                                                                ("obstacle", OBSTACLE))]


#: The legend of every region slice (the pictures' colours and labels,
#: :mod:`reachavoid.viz.continuous_region`), then the robots', the target's and the obstacles' colours.
LEGEND = _legend()


class RequestError(SpecError):
    """A request the viewer refuses (answered with status 400 and this message)."""


def number(v: Any, what: str) -> float:
    """A finite number from JSON (not a boolean)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise RequestError(f"must be a finite number, got {v!r}", field=what)
    return float(v)


def point(v: Any, what: str) -> tuple[float, float]:
    """``[x, y]`` from JSON."""
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise RequestError(f"must be a point [x, y], got {v!r}", field=what)
    return number(v[0], what), number(v[1], what)


def text(v: Any, what: str) -> str:
    """A short string from JSON."""
    if not isinstance(v, str) or not 0 < len(v) <= 200:
        raise RequestError(f"must be a non-empty string, got {v!r}", field=what)
    return v


def toward(src: tuple[float, float], aim: tuple[float, float], reach: float, box: bool) -> tuple[float, float]:
    """The point reached from ``src`` going straight to ``aim`` within ``reach`` (L2, or L-inf when ``box``)."""
    dx, dy = aim[0] - src[0], aim[1] - src[1]
    if box:
        return src[0] + max(-reach, min(reach, dx)), src[1] + max(-reach, min(reach, dy))
    dist = math.hypot(dx, dy)
    if dist <= reach:
        return aim
    return src[0] + dx * reach / dist, src[1] + dy * reach / dist
