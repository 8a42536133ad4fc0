# @package _global_
# Paper Fig. 2: AOFSTSM (SF, no noise) tracking error for beta in {0.1, 0.5, 0.99}.
#   python experiments/fig2_beta.py                 # runs, figures, table
#   aofstsm experiment=fig2_beta --multirun         # the same 3 jobs through the launcher
defaults:
  - override /controller: aofstsm
  - override /observer: state
  - override /noise: none
study:
  name: fig2_beta
  title: "Fig. 2: AOFSTSM tracking error for different beta"
  figures: [tracking_error_difference]
hydra:
  sweeper:
    params:
      controller.beta: 0.1,0.5,0.99
