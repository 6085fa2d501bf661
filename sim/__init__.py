"""The physics harness (``trailblaze.sim``): the Go1, its world, runs and the CLI."""
