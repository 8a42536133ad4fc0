# @package _global_
# Tune the AOFSTSM gains in output feedback (Levant's differentiator, model §4), with its L:
#   aofstsm hparams_search=aofstsm_of
#   aofstsm hparams_search=aofstsm_of noise=paper objective.seeds=[0,1,2] objective.aggregate=mean_std
# (the last: a robust score over three noise realisations, each trial's seeds in one kernel call).
defaults:
  - aofstsm_sf
  - override /observer: output
  - _self_

hydra:
  sweeper:
    study_name: aofstsm_of
    params:
      observer.L: tag(log, interval(100.0, 100000.0))
