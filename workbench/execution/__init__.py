"""Executing plans: time-varying LQR along a plan and the plan's parameter sensitivity
(:mod:`.lqr`), perturbation files (:mod:`.perturbation`), the plan on a perturbed plant,
open and closed loop, and Monte-Carlo statistics (:mod:`.closed_loop`)."""
