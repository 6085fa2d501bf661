"""Many runs: plans, backends (processes or Ray), results on disk, sweeps."""
