# @package _global_
# Output feedback with N = diag(0.5, 5) and L = 1e4: tracks well (README table, docs/model.md §7).
#   aofstsm experiment=tuned_of
defaults:
  - override /observer: output

controller:
  N: [0.5, 5.0]
observer:
  L: 1.0e4
