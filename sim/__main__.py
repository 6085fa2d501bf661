"""``python -m sim`` is the ``trailblaze`` command."""

from trailblaze.sim.cli import main

raise SystemExit(main())
