"""``python -m reachavoid.cli``."""

from reachavoid.cli.parser import main

raise SystemExit(main())
