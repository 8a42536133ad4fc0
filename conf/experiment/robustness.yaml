# @package _global_
# Extension the paper argues for but does not show: metrics against measurement-noise power
# (0 ... 10x the paper's) and against a parametric mismatch of both link masses (-50 % ... +50 %),
# for the proposed method (SF, OF) and FONFTSM (SF). The controllers are model-free, so a
# mismatch is simply a different true plant.
study:
  name: robustness
  title: "Robustness: noise power and link-mass mismatch"
  figures: [robustness]
  cases:
    "AOFSTSM (SF)": [controller=aofstsm, observer=state]
    "AOFSTSM (OF)": [controller=aofstsm, observer=output]
    "FONFTSM (SF)": [controller=fonftsm, observer=state]
  axes:
    noise_level:
      label: "noise power / paper's (4e-8)"
      keys: [noise.power]
      base: [4.0e-8]
      levels: [0.0, 0.5, 1.0, 2.0, 5.0, 10.0]
    mass_scale:
      label: "link masses / nominal"
      keys: [plant.m1, plant.m2]
      base: [0.1, 0.1]
      levels: [0.5, 0.75, 1.0, 1.25, 1.5]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      noise.power: 0.0,2.0e-8,4.0e-8,8.0e-8,2.0e-7,4.0e-7
