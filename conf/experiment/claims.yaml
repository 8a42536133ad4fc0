# @package _global_
# The paper's claims (docs/model.md §9) as decision rules over paired samples:
#   aofstsm experiment=claims            (a part of experiment=paper)
# Each comparison runs `samples` paired samples per side (the same draws on both sides): noise
# seeds under measurement noise; initial condition, sines trajectory and plant perturbation
# (+-20 % on m1, m2, I1, I2, l1, l2) without noise (aofstsm/study/compare.py). Each rule gives one
# row of claims.parquet: the effect with its 95 % bootstrap CI, the Wilcoxon p-value (Holm-
# adjusted over the table), P(a better than b) and the verdict at alpha.
study:
  name: claims
  kind: claims
  title: "The paper's claims as decision rules"
  samples: 30
  seed: 0
  alpha: 0.05
  # Precondition thresholds: "tracks" = RMSE after the transient <= bound [rad] on both sides
  # (the figures' scale); "matched" = each side within band x the better side's RMSE.
  bound: 1.0e-2
  band: 2.0
  # Thresholds read inside the kernel, whose comparisons run again at each value: none here (it
  # would triple the runs of experiment=paper); experiment=claims_sensitivity sets them.
  # bound and band are re-decided from the stored metrics in either case (sensitivity.parquet).
  reruns: {}
  settings:
    as printed: []
    as intended: ["controller.N=[0.5,5.0]", "observer.L=1.0e4"]
  comparisons:
    - case: "SF, no noise"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM, β = 0.99": [controller=aofstsm, observer=state, noise=none, controller.beta=0.99]}
      b:
        "AOFSTSM, β = 0.1": [controller=aofstsm, observer=state, noise=none, controller.beta=0.1]
        "AOFSTSM, β = 0.5": [controller=aofstsm, observer=state, noise=none, controller.beta=0.5]
      rules:
        - {claim: "1", metric: rmse_after, precondition: tracks,
           statement: "β = 0.99 tracks better than β = 0.1 and 0.5"}
    - case: "SF, no noise"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=none]}
      b: {"FONFTSM (SF)": [controller=fonftsm, observer=state, noise=none]}
      rules: &clean
        - {claim: "2", metric: convergence_time_j1, effect: difference, censored: true,
           statement: "converges sooner than FONFTSM (joint 1)"}
        - {claim: "2", metric: convergence_time_j2, effect: difference, censored: true,
           statement: "converges sooner than FONFTSM (joint 2)"}
        - {claim: "2", metric: chattering_hf, precondition: matched,
           statement: "chatters less than FONFTSM at matched tracking"}
        - {claim: "C", metric: rmse_after, precondition: tracks,
           statement: "tracks better than FONFTSM (the conclusion)"}
    - case: "OF, no noise"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM (OF)": [controller=aofstsm, observer=output, noise=none]}
      b: {"FONFTSM (OF)": [controller=fonftsm, observer=output, noise=none]}
      rules: *clean
    - case: "SF, noise"
      factors: [noise]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=paper]}
      b: {"FONFTSM (SF)": [controller=fonftsm, observer=state, noise=paper]}
      rules: &noisy
        - {claim: "3", metric: chattering_hf, precondition: matched,
           statement: "under noise chatters less than FONFTSM at matched tracking"}
        - {claim: "C", metric: rmse_after, precondition: tracks,
           statement: "under noise tracks better than FONFTSM (the conclusion's robustness)"}
    - case: "OF, noise"
      factors: [noise]
      a: {"AOFSTSM (OF)": [controller=aofstsm, observer=output, noise=paper]}
      b: {"FONFTSM (OF)": [controller=fonftsm, observer=output, noise=paper]}
      rules: *noisy
