kind: user_members.wave
params:
  offset: [0.0, 0.2]
  amplitude: 0.3
  omega: 2.0
