"""``python -m sim`` is the ``trailblaze`` command."""

from sim.cli import main

raise SystemExit(main())
