# aofstsm default job: the paper's state-feedback AOFSTSM run (Sect. 5.1, beta = 0.99),
# with SPEC's corrections (textbook gravity, tau = N u). Each group's file says where it
# departs from the printed paper.
defaults:
  - plant: two_link
  - trajectory: paper    # q_d of Sect. 5.1, closed-form derivatives (sines, min_jerk: any n)
  - controller: aofstsm
  - observer: state
  - memory: full
  - noise: none
  - _self_
  - experiment: null   # presets in conf/experiment/ come last so they can set anything

metrics:
  transient: 1.0       # metrics "after" use t >= transient [s]
  convergence_tol: 0.01  # |e| bound for the convergence time [rad]
  divergence_bound: 100.0  # |q| above this [rad] flags the run as diverged

output:
  timeseries: true
  decimation: 1

dt: 0.001              # fixed step [s] (paper: RK, 0.001 s)
T: 10.0                # duration [s]
seed: 0                # measurement-noise seed

# Set by conf/experiment/* presets: a study of several runs, figures and a report.
study: null
