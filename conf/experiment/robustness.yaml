# @package _global_
# Robustness, which the paper argues for but does not show: the metrics against the plant's
# inertias and lengths (I1, I2, l1, l2), a payload at the tip, the disturbance amplitude and the
# measurement-noise power, one axis at a time (the others nominal). The controllers are
# model-free, so a mismatch is simply a different true plant. m1 and m2 alone barely move M22
# (= m2 l2² + I2, docs/model.md §1), so the axes are the terms that do.
#
# Every point runs `study.seeds` times under the paper's noise (noise=paper; seeds 0 … n−1) and
# the figure draws the mean with its 95 % bootstrap CI over the seeds (aofstsm.study.robustness).
#
# Each controller runs at the printed gains (Table 2) and at the gains tuned for its case under
# the paper's noise, fixed here from the tuned comparison committed at 9e926aa (`git show
# 9e926aa:experiments/results/tuned_comparison/tuned.parquet`, rows aofstsm_SF_paper,
# aofstsm_OF_paper, fonftsm_SF_paper, column `params`). That comparison tuned the gains without
# an actuator limit, as these runs have none; today's tuned comparison tunes under the arm's
# torque limit (actuator=limited), for which these runs would need that limit too. FONFTSM (OF)
# is left out: it diverges at the printed gains and at its tuned ones (the same table's status
# column).
# T = 5 s: the transient is 1 s (metrics.transient), and 4 s of tracking settle the metrics;
# 1680 runs at 10 s would double the study's share of `aofstsm experiment=paper`.
T: 5.0

study:
  name: robustness
  title: "Robustness: plant inertias and lengths, payload, disturbance and noise"
  figures: [robustness]
  seeds: 10
  omitted: "FONFTSM (OF): left out, it diverges at the printed and at its tuned gains"
  cases:
    "AOFSTSM (SF), printed": [controller=aofstsm, observer=state, noise=paper]
    "AOFSTSM (SF), tuned": [controller=aofstsm, observer=state, noise=paper,
      "controller.N=[0.7786,3.066]", controller.k1=162.8, controller.k2=99.66,
      controller.k1_bar=6.678, controller.k2_bar=2.476, controller.beta=0.4190,
      controller.nu=0.7703]
    "AOFSTSM (OF), printed": [controller=aofstsm, observer=output, noise=paper]
    "AOFSTSM (OF), tuned": [controller=aofstsm, observer=output, noise=paper,
      "controller.N=[0.05992,0.8438]", controller.k1=189.4, controller.k2=1.865,
      controller.k1_bar=0.2630, controller.k2_bar=6.000, controller.beta=0.3833,
      controller.nu=0.6578, observer.L=2407.0]
    "FONFTSM (SF), printed": [controller=fonftsm, observer=state, noise=paper]
    "FONFTSM (SF), tuned": [controller=fonftsm, observer=state, noise=paper,
      "controller.N=[0.7834,1.068]", controller.k1=2.639, controller.k2=3.328,
      controller.k1_bar=0.03151, controller.k2_bar=12.81, controller.beta=0.4966,
      controller.nu=0.6324, controller.gamma1=2.597, controller.rho=0.4247]
  axes:
    I1:
      label: "I1 / nominal (0.1 kg m²)"
      keys: [plant.I1]
      base: [0.1]
      levels: [0.5, 1.0, 1.5, 2.0]
    I2:
      label: "I2 / nominal (5 kg m²)"
      keys: [plant.I2]
      base: [5.0]
      levels: [0.5, 1.0, 1.5, 2.0]
    l1:
      label: "l1 / nominal (1 m)"
      keys: [plant.l1]
      base: [1.0]
      levels: [0.5, 1.0, 1.5, 2.0]
    l2:
      label: "l2 / nominal (0.85 m)"
      keys: [plant.l2]
      base: [0.85]
      levels: [0.5, 1.0, 1.5, 2.0]
    # The paper's arm is a point mass m2 at the tip (M22 = m2 l2² + I2): a payload p is
    # m2 = 0.1 kg + p. Levels 1, 6, 11, 21 are payloads of 0, 0.5, 1, 2 kg.
    payload:
      label: "tip mass m2 / 0.1 kg"
      keys: [plant.m2]
      base: [0.1]
      levels: [1.0, 6.0, 11.0, 21.0]
    disturbance:
      label: "disturbance d / paper's"
      keys: [plant.disturbance_scale]
      base: [1.0]
      levels: [0.0, 1.0, 5.0, 10.0]
    noise:
      label: "noise power / paper's (4e-8)"
      keys: [noise.power]
      base: [4.0e-8]
      levels: [0.0, 1.0, 5.0, 10.0]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      noise.power: 0.0,2.0e-8,4.0e-8,8.0e-8,2.0e-7,4.0e-7
