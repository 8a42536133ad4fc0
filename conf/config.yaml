# aofstsm default job: the paper's state-feedback AOFSTSM run (Sect. 5.1, beta = 0.99),
# with the corrections of docs/model.md (textbook gravity, tau = N u). Each group's file says where it
# departs from the printed paper. Every key is typed by the schema `aofstsm_schema`
# (generated from aofstsm/config/tree.py); ranges are checked right after composition.
defaults:
  - aofstsm_schema
  - plant: two_link
  - trajectory: paper    # q_d of Sect. 5.1, closed-form derivatives (sines, min_jerk: any n)
  - controller: aofstsm
  - observer: state
  - memory: soe      # O(1) per step, 4e-11 of the direct GL sum (memory=full: the direct sum)
  - noise: none
  - actuator: ideal  # actuator=limited: lag, rate limit, saturation (docs/model.md §12)
  - sensor: ideal    # sensor=encoder: quantization and delay
  - output: full
  - _self_
  - experiment: null   # presets in conf/experiment/ come last so they can set anything
  # The sweeper: hparams_search/none picks hydra/sweeper=batch (Hydra's basic sweeper; leaves
  # composing each job to the batch launcher); a tuning preset (conf/hparams_search/) picks an
  # Optuna sweeper instead (an override here, in the primary config, would beat the preset's).
  - hparams_search: none
  - override hydra/launcher: batch   # --multirun runs batches of the kernel (hydra/launcher=basic: one job at a time)

metrics:
  transient: null      # metrics "after" use t >= transient [s]; null: the paper's 1 s (T/2 when T < 2 s)
  convergence_tol: 0.01  # |e| bound for the convergence time [rad]
  divergence_bound: 100.0  # |q| above this [rad] flags the run as diverged
  chattering_cutoff: null  # chattering_hf cutoff [Hz], < 1/(2 dt); null: 50 Hz (NaN if dt >= 0.01)

dt: 0.001              # fixed step [s] (paper: RK, 0.001 s)
control_dt: null       # controller/observer/memory period [s], a multiple of dt (null: dt)
T: 10.0                # duration [s]
seed: 0                # measurement-noise seed
resume: false          # skip runs whose summary row is already in the results directory
memory_budget: null    # bytes a kernel call may use (null: 80 % of the available memory)

# What a job returns to a tuning sweeper (hydra/sweeper=optuna, aofstsm_optuna) and to
# aofstsm.tune; scoring and penalties in aofstsm/tuning/objective.py.
objective:
  metric: rmse_after   # a summary metric, overall or per joint (rmse_after_j2); a list: multi-objective
  direction: minimize  # or maximize; a list as long as metric
  seeds: null          # a list of noise seeds: each trial runs once per seed (one kernel call)
  aggregate: mean      # mean | mean_std (mean + k * std over the seeds)
  k: 1.0
  torque_limit: null   # peak |tau| bound [N m]: over it the trial scores a penalty
  chattering_limit: null  # chattering_hf bound [N m]: over it the trial scores a penalty
  penalty: 1.0e6       # penalty scale p: over-limit (p, 2p], diverged (2p, 3p], invalid 3p

hydra:
  job:
    name: aofstsm
  # Hydra's job logging: each job's .log file gets every line with a timestamp; the terminal
  # shows the message alone, as the command has always printed it.
  job_logging:
    formatters:
      message:
        format: "%(message)s"
    handlers:
      console:
        formatter: message
  help:
    app_name: aofstsm
    header: |
      aofstsm: fractional-order super-twisting SMC of a robot manipulator (one run, or a
      sweep with --multirun). Results: summary/ and timeseries/ Parquet in the run/sweep dir.
    footer: |
      Examples:
        aofstsm observer=output controller.beta=0.5
        aofstsm --multirun controller.beta=0.1,0.5,0.99 controller.nu=0.6,0.8
        aofstsm experiment=paper_beta --multirun
      Show the resolved config: aofstsm --cfg job. Hydra's own options: aofstsm --hydra-help

# Set by conf/experiment/* study presets: several runs, figures and a report (aofstsm.study).
study: null
