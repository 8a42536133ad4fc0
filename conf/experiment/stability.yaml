# @package _global_
# Stability maps (aofstsm.study.stability): heat maps of the divergence fraction and of the
# tracking (median RMSE after the transient) over two settings at a time, each cell over
# `study.seeds` noise seeds under the paper's noise:
#   - OF: the differentiator's L × the gain N, for AOFSTSM with output feedback;
#   - SF: the fractional orders β × ν, for AOFSTSM with state feedback.
# N runs as a multiple of diag(0.5, 5), the inertia-matched shape of docs/model.md §7 (the
# printed N = diag(0.1, 0.1) starves joint 2 whatever β, ν or L, so its maps would only show
# that); the SF map holds N at diag(0.5, 5) itself. Everything else is the paper's run.
#   aofstsm experiment=stability
T: 5.0   # the transient is 1 s; 4 s of tracking settle the metric (as the robustness study)

study:
  name: stability
  kind: stability
  title: "Stability maps: AOFSTSM, divergence and tracking under the paper's noise"
  figures: [stability]
  seeds: 3
  maps:
    OF:
      label: "AOFSTSM (OF), L × N"
      overrides: [controller=aofstsm, observer=output, noise=paper]
      x:
        key: observer.L
        label: "differentiator gain L"
        base: 1.0
        levels: [100.0, 300.0, 1000.0, 3000.0, 10000.0, 30000.0, 100000.0, 300000.0]
      y:
        key: controller.N
        label: "N / diag(0.5, 5)"
        base: [0.5, 5.0]
        levels: [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0]
    SF:
      label: "AOFSTSM (SF), β × ν"
      overrides: [controller=aofstsm, observer=state, noise=paper, "controller.N=[0.5,5.0]"]
      x:
        key: controller.beta
        label: "β"
        levels: [0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9, 0.99]
      y:
        key: controller.nu
        label: "ν"
        levels: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95]
