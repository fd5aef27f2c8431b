"""The judge of every plan: an independent re-simulation with its metrics and constraint
margins (:mod:`.verify`) and plan-quality warnings (:mod:`.quality`)."""
