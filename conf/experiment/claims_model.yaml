# @package _global_
# The model choices that decide the claims (docs/model.md §5, §6, §9, §11), under the claims'
# decision rules and statistics (the same paired samples, bootstrap CIs, Wilcoxon with Holm):
#   aofstsm experiment=claims_model
# - the comparator's two surfaces: FONFTSM as reconstructed (its gamma2 < 1 term is singular as
#   beta -> 1) and the nonsingular variant fonftsm_ns;
# - the two operators under noise: the GL memory the formulas define (memory=soe) and FOMCON's
#   Oustaloup chain (memory=oustaloup), on both sides;
# - an ablation of AOFSTSM: without the adaptive term (sigma_hat(0) = 0, gamma = 0), without the
#   fractional term (k1_bar -> 0: 1e-9, the range is open at 0) and the plain super-twisting STA;
# - Table 1's I2 = 5 kg m^2, which we cannot check, against I2 = 0.05 (a what-if setting).
study:
  name: claims_model
  kind: claims
  title: "The claims under the model's choices: comparator surface, operator, ablation, I2"
  samples: 30
  seed: 0
  alpha: 0.05
  bound: 1.0e-2
  band: 2.0
  reruns: {}
  settings:
    as printed: []
    as intended: ["controller.N=[0.5,5.0]", "observer.L=1.0e4"]
    "as printed, I2 = 0.05": ["plant.I2=0.05"]
  comparisons:
    - case: "SF, no noise, nonsingular comparator"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=none]}
      b: {"FONFTSM-NS (SF)": [controller=fonftsm_ns, observer=state, noise=none]}
      rules: &clean
        - {claim: "2", metric: convergence_time_j1, effect: difference, censored: true,
           statement: "converges sooner than the comparator (joint 1)"}
        - {claim: "2", metric: convergence_time_j2, effect: difference, censored: true,
           statement: "converges sooner than the comparator (joint 2)"}
        - {claim: "2", metric: chattering_hf, precondition: matched,
           statement: "chatters less than the comparator at matched tracking"}
        - {claim: "C", metric: rmse_after, precondition: tracks,
           statement: "tracks better than the comparator (the conclusion)"}
    - case: "SF, noise, nonsingular comparator"
      factors: [noise]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=paper]}
      b: {"FONFTSM-NS (SF)": [controller=fonftsm_ns, observer=state, noise=paper]}
      rules: &noisy
        - {claim: "3", metric: chattering_hf, precondition: matched,
           statement: "under noise chatters less than the comparator at matched tracking"}
        - {claim: "C", metric: rmse_after, precondition: tracks,
           statement: "under noise tracks better than the comparator"}
    - case: "SF, noise, Oustaloup operator"
      factors: [noise]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=paper, memory=oustaloup]}
      b: {"FONFTSM (SF)": [controller=fonftsm, observer=state, noise=paper, memory=oustaloup]}
      rules: *noisy
    - case: "OF, noise, Oustaloup operator"
      factors: [noise]
      a: {"AOFSTSM (OF)": [controller=aofstsm, observer=output, noise=paper, memory=oustaloup]}
      b: {"FONFTSM (OF)": [controller=fonftsm, observer=output, noise=paper, memory=oustaloup]}
      rules: *noisy
    - case: "SF, no noise, ablation"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=none]}
      b:
        "without the adaptive term": [controller=aofstsm, observer=state, noise=none,
                                      "controller.sigma_hat0=[0.0,0.0,0.0]", controller.gamma=0.0]
        "without the fractional term": [controller=aofstsm, observer=state, noise=none,
                                        controller.k1_bar=1.0e-9]
        "STA (SF)": [controller=sta, observer=state, noise=none]
      rules:
        - {claim: "A", metric: rmse_after, precondition: finishes,
           statement: "the whole law tracks better than without this part"}
    - case: "SF, noise, ablation"
      factors: [noise]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=paper]}
      b:
        "without the adaptive term": [controller=aofstsm, observer=state, noise=paper,
                                      "controller.sigma_hat0=[0.0,0.0,0.0]", controller.gamma=0.0]
        "without the fractional term": [controller=aofstsm, observer=state, noise=paper,
                                        controller.k1_bar=1.0e-9]
        "STA (SF)": [controller=sta, observer=state, noise=paper]
      rules:
        - {claim: "A", metric: rmse_after, precondition: finishes,
           statement: "under noise the whole law tracks better than without this part"}
