# @package _global_
# Paper Fig. 2 "as intended": fig2_beta with N matched to the inertia, N = diag(0.5, 5)
# (docs/model.md §7: the printed N = 0.1 starves joint 2, M22 = 5.07 kg m²). The report puts
# its figure next to the printed one.
#   python experiments/paper.py      # (part of the paper study)
defaults:
  - override /controller: aofstsm
  - override /observer: state
  - override /noise: none
controller:
  N: [0.5, 5.0]
study:
  name: fig2_beta_matched
  title: "Fig. 2 as intended (N = diag(0.5, 5)): AOFSTSM tracking error for different beta"
  figures: [tracking_error_difference]
hydra:
  sweeper:
    params:
      controller.beta: 0.1,0.5,0.99
