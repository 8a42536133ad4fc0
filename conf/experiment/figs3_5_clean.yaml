# @package _global_
# Paper Figs. 3-5: SF and OF AOFSTSM vs FONFTSM without measurement noise
# (position tracking, tracking error, control torques).
defaults:
  - override /noise: none
study:
  name: figs3_5_clean
  title: "Figs. 3-5: AOFSTSM (SF, OF) vs FONFTSM, no noise"
  figures: [position, tracking_error, torque]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      observer: state,output
