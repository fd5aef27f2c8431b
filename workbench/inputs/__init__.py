"""Everything a user writes, read safely: files (:mod:`.reading`), numbers and formulas
(:mod:`.expressions`, never eval), checked values and settings schemas
(:mod:`.validation`), and the error family (:mod:`.errors`).  Imports nothing of nhplan."""
