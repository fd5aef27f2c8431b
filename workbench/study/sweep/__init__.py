"""Studies over many tasks: sweep files (:mod:`.spec`), the SQLite run database
(:mod:`.database`), executors and the one writer (:mod:`.runner`), reports
(:mod:`.report`) and the throughput benchmark (:mod:`.benchmark`)."""
