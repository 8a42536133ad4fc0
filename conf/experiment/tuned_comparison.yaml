# @package _global_
# The fair comparison: AOFSTSM, OFSTSM, FONFTSM and the baselines STA, boundary-layer SMC and
# computed-torque PD, each in SF and OF, each tuned on every parameter it reads with the same
# budget rule, sampler and objective over several sampler seeds, under an in-loop torque
# saturation from the arm, then re-run on held-out splits (aofstsm/study/comparison.py):
#   python experiments/tuned_comparison.py        # -> experiments/results/tuned_comparison/
#   aofstsm experiment=tuned_comparison           # the same, into Hydra's run folder
#   aofstsm experiment=tuned_comparison study.n_trials=32 study.max_trials=32 \
#       study.pareto.n_trials=32                                               # quick look
defaults:
  - override /memory: soe      # O(1) per step (model §5): the fastest memory
  - override /output: summary
  - override /actuator: limited  # tau_max per joint set by study.torque_limit (below)

# The objective every case is tuned on: RMSE after 1 s, among gains within the chattering bound
# (study.chattering_limit). The torque bound is the actuator's saturation in the loop
# (study.torque_limit), not a penalty.
objective:
  metric: rmse_after
  direction: minimize
  torque_limit: null

study:
  name: tuned_comparison
  kind: tuned_comparison
  title: "Tuned comparison: AOFSTSM, OFSTSM, FONFTSM and three baselines with the same budget"
  controllers: [aofstsm, ofstsm, fonftsm, sta, boundary_layer, computed_torque]
  feedback: [state, output]
  noise: [none, paper]
  # The baselines are tuned without noise only: the noisy cases cost one run per tuning seed,
  # and the paper's claims (model §9) compare AOFSTSM with FONFTSM, not with the baselines.
  noisy_controllers: [aofstsm, ofstsm, fonftsm]
  # The adaptive budget, the same rule for every controller: n_trials per case and sampler
  # seed, then batch_size more per seed at a time until the plateau rule holds (the median
  # best-so-far over the sampler seeds improves < 1 % over the last 25 % of the trials,
  # aofstsm.tuning.convergence.PLATEAU_RULE), up to max_trials (null: n_trials, fixed).
  n_trials: 128
  max_trials: 1024
  batch_size: 32         # trials per sampler seed and TPE fit; every seed's batch in one call
  # Optuna's TPE over the joint space (multivariate: one Parzen estimator of every parameter
  # together; aofstsm.tuning.search.make_sampler); `tpe` fits one per parameter
  sampler: tpe_multivariate
  seed: 2024             # the held-out draws
  sampler_seeds: [0, 1, 2, 3, 4]
  tuning_seeds: [0, 1]   # noisy cases: the score is mean + k std over these
  aggregate: mean_std
  k: 1.0
  # actuator.tau_max per joint = factor x the peak |M q̈_d + C q̇_d + G| along the paper's
  # trajectory on the nominal plant (aofstsm.tuning.convergence.torque_limits)
  torque_limit:
    factor: 2.0
  # The single-objective tuning's chattering bound: objective.chattering_limit [N m] on
  # chattering_hf (the RMS of the applied torque above metrics.chattering_cutoff = 50 Hz) =
  # fraction x the largest joint's tau_max above (1 % of it: 0.94 N m on the paper's arm).
  # Gains that chatter more score a penalty. The Pareto studies have no bound.
  chattering_limit:
    fraction: 0.01
  # Held-out splits, each its own: noise seeds (noisy cases only: without noise a seed changes
  # nothing), initial condition, trajectory (random sines), plant (±20 % on m1 … l2), drawn
  # from `seed`; n samples per split and case.
  heldout_seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114,
                  115, 116, 117, 118, 119]
  heldout_splits: [noise, initial_condition, trajectory, plant]
  pareto:                # per controller: RMSE after 1 s vs chattering_hf, NSGA-II, one
    n_trials: 96         # generation of batch_size per sampler seed, every seed in one call
    sampler: nsga2
    # settings [feedback, noise]; every controller, the baselines included, in each
    cases: [[state, none], [output, none], [state, paper]]
    # hypervolume on log10 axes up to this point: RMSE after 1 s [rad], chattering_hf [N m]
    # (the RMS of the applied torque above metrics.chattering_cutoff = 50 Hz)
    reference: [0.1, 100.0]
  # Each controller's parameters ([low, high] uniform, [low, high, log] log-uniform); every
  # parameter the controller reads is searched. The gains' ranges are the same for every
  # controller that reads them, wide enough that no tuned gain sat at a bound before (k1 and
  # k2_bar to 1000, k2 to 500, k1_bar down to 1e-3, phi down to 1e-6, kp to 1e5). N per
  # joint: joint 2's inertia is ~50x joint 1's.
  space:
    aofstsm:
      "controller.N[0]": [0.01, 20.0, log]
      "controller.N[1]": [0.01, 50.0, log]
      controller.k1: [1.0, 1000.0, log]
      controller.k2: [0.5, 500.0, log]
      controller.k1_bar: [0.001, 10.0, log]
      controller.k2_bar: [1.0, 1000.0, log]
      controller.beta: [0.05, 0.99]
      controller.nu: [0.5, 0.95]
      controller.zeta: [0.001, 10.0, log]      # dead zone of the adaptive law (eq. 34)
      controller.gamma: [0.0001, 1.0, log]     # adaptation rate of ς̂
      "controller.sigma_hat0[0]": [0.01, 100.0, log]
      "controller.sigma_hat0[1]": [0.01, 100.0, log]
    ofstsm:                  # ς̂ held at the known bound ς = sigma_hat0: no ζ, γ
      "controller.N[0]": [0.01, 20.0, log]
      "controller.N[1]": [0.01, 50.0, log]
      controller.k1: [1.0, 1000.0, log]
      controller.k2: [0.5, 500.0, log]
      controller.k1_bar: [0.001, 10.0, log]
      controller.k2_bar: [1.0, 1000.0, log]
      controller.beta: [0.05, 0.99]
      controller.nu: [0.5, 0.95]
      "controller.sigma_hat0[0]": [0.01, 100.0, log]
      "controller.sigma_hat0[1]": [0.01, 100.0, log]
    fonftsm:                 # the reconstruction's own exponents and rate (model §6)
      "controller.N[0]": [0.01, 20.0, log]
      "controller.N[1]": [0.01, 50.0, log]
      controller.k1: [1.0, 1000.0, log]
      controller.k2: [0.5, 500.0, log]
      controller.k1_bar: [0.001, 10.0, log]
      controller.k2_bar: [1.0, 1000.0, log]
      controller.beta: [0.05, 0.99]
      controller.nu: [0.5, 0.95]             # γ2 = ν
      controller.gamma1: [1.05, 3.0]
      controller.rho: [0.1, 0.95]
      controller.mu: [0.0001, 1.0, log]        # adaptation rate of K̂2
    sta:
      "controller.N[0]": [0.01, 20.0, log]
      "controller.N[1]": [0.01, 50.0, log]
      controller.k1: [1.0, 1000.0, log]
      controller.k2: [0.5, 500.0, log]
      controller.k2_bar: [1.0, 1000.0, log]
    boundary_layer:
      "controller.N[0]": [0.01, 20.0, log]
      "controller.N[1]": [0.01, 50.0, log]
      controller.k1: [1.0, 1000.0, log]
      controller.k2_bar: [1.0, 1000.0, log]
      controller.params.phi: [1.0e-6, 1.0, log]
    computed_torque:
      "controller.params.kp[0]": [1.0, 100000.0, log]
      "controller.params.kp[1]": [1.0, 100000.0, log]
      "controller.params.kd[0]": [1.0, 1000.0, log]
      "controller.params.kd[1]": [1.0, 1000.0, log]
    output:                  # the differentiator's Lipschitz constant (model §4)
      observer.L: [100.0, 100000.0, log]
