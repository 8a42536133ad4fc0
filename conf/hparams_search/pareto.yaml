# @package _global_
# Multi-objective: tracking error vs chattering (model §8), multi-objective TPE; after the study the
# aofstsm_optuna sweeper writes <sweep dir>/pareto.parquet (every run, flag `pareto`) and
# pareto.png from the sweep's results dataset.
#   aofstsm hparams_search=pareto
#   aofstsm hparams_search=pareto observer=output 'hydra.sweeper.params.observer.L=tag(log, interval(100.0, 100000.0))'
defaults:
  - aofstsm_sf
  - _self_

objective:
  metric: [rmse_after, chattering]
  direction: [minimize, minimize]

hydra:
  sweeper:
    study_name: aofstsm_pareto
