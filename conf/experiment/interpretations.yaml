# @package _global_
# One run per interpretation docs/model.md §1-§6 settles, to show its effect on the paper's SF/OF
# AOFSTSM run (table only). Each case is a list of overrides on the defaults.
study:
  name: interpretations
  title: "Effect of each interpretation"
  figures: []
  cases:
    "SF, as settled (textbook gravity, full memory, tau = N u)": []
    "SF, gravity as printed": [plant.gravity=as_printed]
    "SF, 1000-sample window memory": [memory=window]
    "SF, Caputo instead of Riemann-Liouville": [memory.definition=caputo]
    "SF, N = diag(0.5, 5) (matched to M)": ["controller.N=[0.5,5.0]"]
    "OF, L = 1e2": [observer=output, observer.L=1e2]
    "OF, L = 1e3": [observer=output, observer.L=1e3]
    "OF, L = 1e4": [observer=output, observer.L=1e4]
    "OF, N = diag(0.5, 5), L = 1e3, taylor": [observer=output, "controller.N=[0.5,5.0]", observer.L=1e3]
    "OF, N = diag(0.5, 5), L = 3e3, taylor": [observer=output, "controller.N=[0.5,5.0]", observer.L=3e3]
    "OF, N = diag(0.5, 5), L = 3e3, euler": [observer=output, "controller.N=[0.5,5.0]", observer.L=3e3, observer.discretization=euler]
    "OF, N = diag(0.5, 5), L = 1e4, taylor": [observer=output, "controller.N=[0.5,5.0]", observer.L=1e4]
