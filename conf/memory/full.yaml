# Full Grünwald-Letnikov memory: the reference (SPEC §5).
kind: full
window_length: 1000
definition: riemann_liouville
soe_exact: 64
soe_terms: 20
