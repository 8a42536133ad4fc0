# Model-based variant (Sect. 4.1): sigma_hat0 is held fixed as the known bound.
defaults:
  - aofstsm
  - _self_
kind: ofstsm
