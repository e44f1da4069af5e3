"""Studies and tools on top of runs: benchmark, convergence, causes, evidence, endurance, model export and
measurements."""
