"""``python -m trailblaze`` is the ``trailblaze`` command."""

from trailblaze.sim.cli import main

raise SystemExit(main())
