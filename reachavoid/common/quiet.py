"""Silence the import-time chatter of polytope and TuLiP (missing optional cvxopt).

Both log a warning through :mod:`logging` when they are imported without cvxopt;
reachavoid does not use those code paths. TuLiP also imports the deprecated
``pkg_resources``; that one warning is filtered, and only for that module.
"""

import logging
import warnings

for _name in ("polytope", "polytope.polytope", "tulip", "tulip.interfaces", "tulip.abstract"):
    logging.getLogger(_name).setLevel(logging.ERROR)

warnings.filterwarnings("ignore", message="pkg_resources is deprecated", category=UserWarning)
