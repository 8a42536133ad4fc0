# @package _global_
# Issue 6: the model-free claim beyond two joints. AOFSTSM on the PUMA 560 (conf/plant/puma560.yaml)
# tracking a sum of sines about the nominal pose qn; experiments/puma560.py runs it for every
# controller kind x {SF, OF} x {no noise, paper noise}. `aofstsm experiment=puma560` runs
# the study grid below through aofstsm.study; with --multirun, one job each.
#
# Settings and why (none of them is the paper's, which has a 2-DOF arm):
#  - N = diag M(qn) (the toolbox's inertia at qn, rounded): tau = N u makes u an acceleration,
#    so N must scale with each joint's inertia; the paper's N = 0.1 starves the big joints;
#  - k2_bar = 20 (paper 60): with 60 the OF loop under the paper's noise diverges within 0.5 s
#    for every L tried (2e3 ... 3e4); 20 keeps all four cases stable;
#  - L = 4e3 on every joint: L = 2e3 and below diverges in OF (noise-free at 1e3, noisy at 2e3).
defaults:
  - override /plant: puma560
  - override /trajectory: sines

# Start 0.1 rad off the trajectory on every joint (q_d(0) = qn), so convergence is visible.
plant:
  q0: [0.1, 0.8853981633974483, -3.041592653589793, 0.1, 0.8853981633974483, 0.1]

trajectory:
  offset: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]
  amplitude: [0.3, 0.2, 0.3, 0.4, 0.3, 0.5]
  frequency: [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]
  phase: 0.0

controller:
  N: [3.7, 4.4, 0.94, 0.19, 0.17, 0.19]
  k2_bar: 20.0

observer:
  L: 4000.0

metrics:
  convergence_tol: 0.05   # rad; the default 0.01 is about the steady error here

T: 10.0

study:
  name: puma560
  title: "PUMA 560: AOFSTSM, FONFTSM and OFSTSM"
  figures: [tracking_error, torque]
  # One message per figure: at one feedback and noise setting (4 settings, one figure each),
  # how the three controllers track, and what torque each demands (a pair of columns per
  # controller, its own scale: every panel holds one trace, so no noisy band hides a clean
  # one). The SF/OF and noise comparisons are the metrics table's.
  figure_split:
    tracking_error: [feedback, noise]
    torque: [feedback, noise]

hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm,ofstsm
      observer: state,output
      noise: none,paper
