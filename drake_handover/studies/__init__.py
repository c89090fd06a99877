"""Many runs: the Monte Carlo studies, sweeps and their executors (above the jobs)."""
