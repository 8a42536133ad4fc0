# @package _global_
# Sweep that looks for settings where claim 2 (proposed SF/OF converge faster and chatter
# less than FONFTSM, no noise) holds: controller x feedback x N x GL definition (table only).
# OF uses L = 1e4, the smallest L in the README's table that keeps OF with N = diag(0.5, 5) stable.
defaults:
  - override /noise: none
study:
  name: claim2_search
  title: "Claim 2 search: controller x feedback x N x GL definition"
  figures: []
observer:
  L: 1.0e4
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      observer: state,output
      controller.N: "[0.1,0.1],[0.5,5.0]"
      memory.definition: riemann_liouville,caputo
