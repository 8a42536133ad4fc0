# A planar 3-link arm in the vertical x-y plane (standard DH, joint axes along z, gravity -y).
# Links are uniform rods: COM at the middle (r = [-l/2, 0, 0] in the DH frame at the tip),
# inertia about the COM m l^2 / 12 about the frame's y and z axes. Small motors (Jm, G = 1) and
# joint friction; no disturbance. Illustrative values (not a commercial arm).
kind: serial
convention: standard
gravity_vector: [0.0, -9.81, 0.0]
coulomb_velocity: 0.01   # Coulomb friction smoothed as tanh(q̇ / 0.01 rad/s)
links:
  - {joint: revolute, a: 0.5, m: 2.0, r: [-0.25, 0.0, 0.0], I: [0.0, 0.041667, 0.041667, 0.0, 0.0, 0.0],
     Jm: 0.02, B: 0.1, Tc: 0.05}
  - {joint: revolute, a: 0.4, m: 1.5, r: [-0.2, 0.0, 0.0], I: [0.0, 0.02, 0.02, 0.0, 0.0, 0.0],
     Jm: 0.01, B: 0.1, Tc: 0.05}
  - {joint: revolute, a: 0.3, m: 1.0, r: [-0.15, 0.0, 0.0], I: [0.0, 0.0075, 0.0075, 0.0, 0.0, 0.0],
     Jm: 0.005, B: 0.05, Tc: 0.02}
q0: [0.3, -0.4, 0.2]
qdot0: 0.0
