# A user member's conf file, found through hydra.searchpath: its module path and parameters.
feedback: user_members.hgo
params:
  eps: 0.02
