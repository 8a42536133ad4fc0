# A user member's conf file, found through hydra.searchpath: its module path and parameters.
kind: user_members.friction_arm
params:
  fv: [0.5, 0.5]
  fc: 0.2
  vc: 0.05
