"""Analysis of models and of the paper: symbolic proofs (:mod:`.symbolic`), feedback
equivalences (:mod:`.equivalence`), the paper audit (:mod:`.paper`) and model
descriptions (:mod:`.describe`)."""
