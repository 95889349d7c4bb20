"""The command line, one module per command: ``reachavoid synth|query|matrix|games|simulate|next|sweep SPEC``.

:mod:`reachavoid.cli.parser` builds the parser and dispatches; the per-game
command code (``continuous``, ``continuous_team``, ``teams``, ...) sits beside it.
"""

from reachavoid.cli.parser import main

__all__ = ["main"]
