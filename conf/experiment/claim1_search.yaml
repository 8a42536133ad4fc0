# @package _global_
# Sweep that looks for settings where claim 1 (beta = 0.99 tracks better than 0.1 and 0.5)
# holds on every joint: beta x k1_bar x N, SF AOFSTSM, no noise (table only).
defaults:
  - override /controller: aofstsm
  - override /observer: state
  - override /noise: none
study:
  name: claim1_search
  title: "Claim 1 search: beta x k1_bar x N"
  figures: []
hydra:
  sweeper:
    params:
      controller.N: "[0.1,0.1],[0.5,5.0]"
      controller.k1_bar: 0.1,1.0,10.0
      controller.beta: 0.1,0.5,0.99
