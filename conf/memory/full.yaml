# Full Grünwald-Letnikov memory: the reference (SPEC §5).
kind: full
window_length: 1000
definition: riemann_liouville
