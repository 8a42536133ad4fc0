# @package _global_
# Paper Figs. 3-5 "as intended": figs3_5_clean with N = diag(0.5, 5) matched to the inertia
# and L = 1e4 (docs/model.md §7: with that N, output feedback needs L >= ~3e3).
defaults:
  - override /noise: none
controller:
  N: [0.5, 5.0]
observer:
  L: 1.0e4
study:
  name: figs3_5_matched
  title: "Figs. 3-5 as intended (N = diag(0.5, 5), L = 1e4): AOFSTSM (SF, OF) vs FONFTSM, no noise"
  figures: [position, tracking_error, torque]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      observer: state,output
