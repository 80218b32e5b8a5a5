"""Studies: sweeps, Monte Carlo, fair comparisons, over many runs."""
