"""Parameter studies on a Dask cluster: ``reachavoid sweep SWEEP.py --out DIR``.

Data flow, one module per step:

- :mod:`~reachavoid.sweep.load`: the sweep file (``base`` and ``grid`` or
  ``cases``) expanded into keyed, validated :class:`Case` objects;
- :mod:`~reachavoid.sweep.kinds`: which scenario types can be swept and how
  (``apply`` a case, ``run`` one), with :mod:`~reachavoid.sweep.grid` for the grid game;
- :mod:`~reachavoid.sweep.runner`: one Dask task per case, retries, each
  settled case written as it ends; :mod:`~reachavoid.sweep.task` and
  :mod:`~reachavoid.sweep.child` and :mod:`~reachavoid.sweep.zygote`: one attempt,
  in a process forked for it on a worker;
- :mod:`~reachavoid.sweep.store`: the output folder (case files, table, manifest);
- :mod:`~reachavoid.sweep.cluster`, :mod:`~reachavoid.sweep.progress`,
  :mod:`~reachavoid.cli.sweep`: the cluster, the progress line, the command.

Nothing here imports dask at import time; the plots are in :mod:`reachavoid.viz.sweep`.
"""

from __future__ import annotations

from reachavoid.sweep.kinds import KINDS, Kind
from reachavoid.sweep.load import Case, Sweep, expand, load_sweep
from reachavoid.sweep.runner import Counts, RunSettings
from reachavoid.sweep.store import CaseStore

__all__ = ["KINDS", "Kind", "Case", "Sweep", "expand", "load_sweep", "Counts", "RunSettings", "CaseStore"]
