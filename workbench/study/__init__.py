"""Studies over many tasks: sweeps (:mod:`.sweep`), the suite (:mod:`.suite`), benchmarks
(:mod:`.benchmark`) and the fuzz suite (:mod:`.fuzzing`)."""
