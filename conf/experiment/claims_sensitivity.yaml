# @package _global_
# The claims study with its in-kernel thresholds moved too:
#   aofstsm experiment=claims_sensitivity
# The comparisons whose rules read the convergence tolerance (claim 2's convergence times), the
# transient (every RMSE after it, and chattering_hf), the chattering_hf cutoff (claims 2 and 3's
# chattering) or, all of them, the torque limit run their paired samples again at each value
# below, in the same batch; sensitivity.parquet and claims_sensitivity.png count the verdicts
# each one flips. torque_limit = v: actuator=limited at v x the arm's rule, 2 x the peak
# inverse-dynamics torque of each sample's own plant and trajectory (the study itself runs the
# ideal actuator); 0.5 to 4 x the rule.
defaults:
  - claims
  - _self_
study:
  name: claims_sensitivity
  title: "The paper's claims as decision rules, with their thresholds moved"
  reruns:
    metrics.convergence_tol: [2.0e-3, 5.0e-3, 2.0e-2, 5.0e-2]
    metrics.transient: [0.5, 2.0, 3.0]
    metrics.chattering_cutoff: [20.0, 100.0, 200.0]
    torque_limit: [0.5, 1.0, 2.0, 4.0]
