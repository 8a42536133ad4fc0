# @package _global_
# No tuning (the default): --multirun enumerates its grid with the batch sweeper
# (hydra/sweeper=batch). The tuning presets beside this file pick an Optuna sweeper instead.
defaults:
  - override /hydra/sweeper: batch
