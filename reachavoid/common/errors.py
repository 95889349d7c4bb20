"""Exceptions of reachavoid: one base class, subclasses of the matching builtins.

Messages name the file, the field and what would be valid. Unrealizable is a
*result* of synthesis, never an exception.
"""

from __future__ import annotations

__all__ = [
    "ReachAvoidError",
    "SpecError",
    "PartitionError",
    "ControlError",
    "RenderError",
    "VerificationError",
    "SizeLimitError",
    "ClusterError",
    "QueryError",
]


class ReachAvoidError(Exception):
    """Base class of every error raised by reachavoid."""


class SpecError(ReachAvoidError, ValueError):
    """A scenario (spec file, option or field) is malformed.

    Parameters
    ----------
    message
        What is wrong and what would be valid.
    source
        The spec file (or ``"<option>"``) the error is about, if known.
    field
        The field of the scenario, if known.
    """

    def __init__(self, message: str, source: str | None = None, field: str | None = None):
        self.source = source
        self.field = field
        self.detail = message
        where = ""
        if source:
            where += f"{source}: "
        if field:
            where += f"field '{field}': "
        super().__init__(where + message)

    def located(self, source: str) -> SpecError:
        """The same error, attributed to ``source`` unless it already names one."""
        if self.source:
            return self
        return SpecError(self.detail, source=source, field=self.field)


class PartitionError(SpecError):
    """Cells that do not tile a convex domain: overlap, gap, non-convex, unknown name."""


class ControlError(ReachAvoidError, RuntimeError):
    """A convex program for one discrete transition failed (infeasible, solver error)."""


class RenderError(ReachAvoidError, RuntimeError):
    """An external renderer (graphviz ``dot``) is missing or failed."""


class VerificationError(ReachAvoidError, AssertionError):
    """An independent check refuted a strategy the tool computed: a bug, never input."""


class SizeLimitError(ReachAvoidError, ValueError):
    """An explicit (enumerating) operation was refused because the arena is too large."""


class ClusterError(ReachAvoidError, RuntimeError):
    """The Dask cluster of a sweep failed (lost scheduler, lost connection); finished cases are kept."""

    def __init__(self, message: str):
        self.detail = message
        super().__init__(message)


class QueryError(SpecError):
    """A next-move query a saved strategy cannot answer: unknown cell, illegal move, losing state."""
