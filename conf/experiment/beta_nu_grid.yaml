# @package _global_
# A beta x nu grid with metrics only: the input of experiments/plot_sweep.py.
#   aofstsm experiment=beta_nu_grid --multirun
defaults:
  - override /output: summary

controller:
  N: [0.5, 5.0]

hydra:
  sweeper:
    params:
      controller.beta: 0.1,0.3,0.5,0.7,0.9,0.99
      controller.nu: 0.6,0.7,0.8,0.9
