# The paper's 2-DOF arm (Table 1, docs/model.md §1) written as a serial DH arm (standard DH).
# It is the same physics as plant=two_link (tests/test_serial.py checks M, C q̇, G to 1e-12):
# the printed M has point masses at the link tips (r = 0 in the DH frame at each tip) and
# I1, I2 added to M11, M22 only -- constant rotor inertias, i.e. armature Jm G^2 with G = 1.
# The arm moves in the vertical x-y plane (joint axes along z), gravity along -y, so
# G is the textbook form (docs/model.md §1). The paper's d is the per-joint disturbance below.
kind: serial
convention: standard
gravity_vector: [0.0, -9.81, 0.0]
links:
  - {joint: revolute, a: 1.0, alpha: 0.0, d: 0.0, m: 0.1, r: [0.0, 0.0, 0.0], Jm: 0.1}
  - {joint: revolute, a: 0.85, alpha: 0.0, d: 0.0, m: 0.1, r: [0.0, 0.0, 0.0], Jm: 5.0}
# d = [0.5 q̇1 + sin 3q1, 1.3 q̇2 - sin 2q2] (docs/model.md §1); disturbance_scale 0 turns it off.
disturbance_scale: 1.0
disturbance_viscous: [0.5, 1.3]
disturbance_amplitude: [1.0, -1.0]
disturbance_frequency: [3.0, 2.0]
q0: [0.1, -0.3]
qdot0: 0.0
