# @package _global_
# Paper Fig. 2 / claim 1 (docs/model.md §9): SF AOFSTSM at beta in {0.1, 0.5, 0.99}, printed gains.
#   aofstsm experiment=paper_beta --multirun
defaults:
  - override /observer: state
  - override /output: decimated

hydra:
  sweeper:
    params:
      controller.beta: 0.1,0.5,0.99
