"""Grid-world evaluation (the paper's Fig. sim metrics and plots) and throughput benchmarks."""
