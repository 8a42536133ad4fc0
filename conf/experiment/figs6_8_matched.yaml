# @package _global_
# Paper Figs. 6-8 "as intended": figs6_8_noise with N = diag(0.5, 5) and L = 1e4.
defaults:
  - override /noise: paper
controller:
  N: [0.5, 5.0]
observer:
  L: 1.0e4
study:
  name: figs6_8_matched
  title: "Figs. 6-8 as intended (N = diag(0.5, 5), L = 1e4): AOFSTSM (SF, OF) vs FONFTSM, noise"
  figures: [position, tracking_error, torque]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      observer: state,output
