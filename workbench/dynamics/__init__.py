"""What planners and verification share: control functions (:mod:`.controls`, read from
descriptions by :mod:`.control_files`), the independent integrator (:mod:`.simulate`) and
the variational system, transition matrix and Gram matrix (12) (:mod:`.jacobian`), and
CasADi functions compiled to C with an on-disk cache (:mod:`.compiled`)."""
