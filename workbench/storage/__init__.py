"""What nhplan writes and keeps: folders written whole (:mod:`.folders`) and the SQLite run
database (:mod:`.run_database`)."""
