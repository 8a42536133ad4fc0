# O(1)-per-step memory (SPEC §5): soe_exact exact GL weights plus soe_terms decaying exponentials
# fitted to the weight tail for the run's beta and horizon (~1e-7 of full memory).
kind: soe
window_length: 1000
definition: riemann_liouville
soe_exact: 64
soe_terms: 20
