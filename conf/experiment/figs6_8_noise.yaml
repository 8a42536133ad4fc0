# @package _global_
# Paper Figs. 6-8: the same comparison under the paper's measurement noise
# (band-limited white noise, power 4e-8 at Ts = 1e-3, docs/model.md §3).
defaults:
  - override /noise: paper
study:
  name: figs6_8_noise
  title: "Figs. 6-8: AOFSTSM (SF, OF) vs FONFTSM, measurement noise"
  figures: [position, tracking_error, torque]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      observer: state,output
