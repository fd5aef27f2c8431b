"""Sweeps: sweep files (:mod:`.spec`), executors and the one writer (:mod:`.runner`),
reports (:mod:`.report`) and the throughput benchmark (:mod:`.benchmark`); the runs live in
the SQLite run database (:mod:`workbench.storage.run_database`)."""
