"""``python -m swarm2d ...``: the same command line as the ``swarm2d`` console script (swarm2d.cli)."""

from swarm2d.cli import main

raise SystemExit(main())
