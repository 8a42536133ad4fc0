# @package _global_
# Multi-objective: tracking error vs chattering (model §8), NSGA-II; after the study the
# aofstsm_optuna sweeper writes <sweep dir>/pareto.parquet (every run, flag `pareto`) and
# pareto.png from the sweep's results dataset.
#   aofstsm hparams_search=pareto
#   aofstsm hparams_search=pareto observer=output 'hydra.sweeper.params.observer.L=tag(log, interval(100.0, 100000.0))'
defaults:
  - aofstsm_sf
  - override /hydra/sweeper/sampler: nsgaii   # optuna 2.10's multi-objective TPE is quadratic per trial
  - _self_

objective:
  metric: [rmse_after, chattering]
  direction: [minimize, minimize]

hydra:
  sweeper:
    study_name: aofstsm_pareto
    sampler:
      _target_: optuna.samplers.NSGAIISampler   # (aofstsm_sf names BatchTPESampler)
      seed: 1234
      population_size: 64   # = n_jobs: one generation per kernel call
