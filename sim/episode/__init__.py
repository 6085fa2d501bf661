"""One physics episode: the runner, the robot as the episode's platform, the run state and
summary, how a run ends, interrupts."""
