# Unimation PUMA 560, standard DH, the parameter set of Corke's Robotics Toolbox (Puma560):
#  - kinematics and link inertial data (masses, COMs, inertias about the COM in the DH link
#    frames) from B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial
#    parameters of the PUMA 560 arm", IEEE ICRA 1986, pp. 510-518;
#  - motor inertia Jm, gear ratios G, viscous B and Coulomb Tc (motor side) from
#    P. Corke, B. Armstrong-Helouvry, "A search for consensus among model parameters reported
#    for the PUMA 560 robot", IEEE ICRA 1994, pp. 1608-1613, as tabulated in
#    P. Corke, "A robotics toolbox for MATLAB", IEEE Robotics & Automation Magazine 3(1), 1996,
#    and in roboticstoolbox-python (models/DH/Puma560.py).
# Link 1's mass is not given (it does not move the dynamics: only its Izz about the joint-1
# axis matters), hence m = 0 with Iyy = 0.35 in DH frame 1 (the z0 axis). d1 = 0 (the base
# height, 0.6718 m in roboticstoolbox-python >= 1.0, does not change the dynamics).
# Friction as in the toolbox: link side B G^2 q̇ and |G| Tc±; armature Jm G^2 on M_ii.
# Checked against the toolbox at the nominal pose qn (tests/test_serial.py).
kind: serial
convention: standard
gravity_vector: [0.0, 0.0, -9.81]
coulomb_velocity: 0.01   # Coulomb friction smoothed as tanh(q̇ / 0.01 rad/s); 0 = sign
links:
  - {joint: revolute, d: 0.0, a: 0.0, alpha: 1.5707963267948966, m: 0.0, r: [0.0, 0.0, 0.0],
     I: [0.0, 0.35, 0.0, 0.0, 0.0, 0.0], Jm: 200.0e-6, G: -62.6111, B: 1.48e-3, Tc: [0.395, -0.435]}
  - {joint: revolute, d: 0.0, a: 0.4318, alpha: 0.0, m: 17.4, r: [-0.3638, 0.006, 0.2275],
     I: [0.13, 0.524, 0.539, 0.0, 0.0, 0.0], Jm: 200.0e-6, G: 107.815, B: 0.817e-3, Tc: [0.126, -0.071]}
  - {joint: revolute, d: 0.15005, a: 0.0203, alpha: -1.5707963267948966, m: 4.8,
     r: [-0.0203, -0.0141, 0.070], I: [0.066, 0.086, 0.0125, 0.0, 0.0, 0.0], Jm: 200.0e-6,
     G: -53.7063, B: 1.38e-3, Tc: [0.132, -0.105]}
  - {joint: revolute, d: 0.4318, a: 0.0, alpha: 1.5707963267948966, m: 0.82, r: [0.0, 0.019, 0.0],
     I: [1.8e-3, 1.3e-3, 1.8e-3, 0.0, 0.0, 0.0], Jm: 33.0e-6, G: 76.0364, B: 71.2e-6,
     Tc: [11.2e-3, -16.9e-3]}
  - {joint: revolute, d: 0.0, a: 0.0, alpha: -1.5707963267948966, m: 0.34, r: [0.0, 0.0, 0.0],
     I: [0.3e-3, 0.4e-3, 0.3e-3, 0.0, 0.0, 0.0], Jm: 33.0e-6, G: 71.923, B: 82.6e-6,
     Tc: [9.26e-3, -14.5e-3]}
  - {joint: revolute, d: 0.0, a: 0.0, alpha: 0.0, m: 0.09, r: [0.0, 0.0, 0.032],
     I: [0.15e-3, 0.15e-3, 0.04e-3, 0.0, 0.0, 0.0], Jm: 33.0e-6, G: 76.686, B: 36.7e-6,
     Tc: [3.96e-3, -10.5e-3]}
# The toolbox's nominal pose qn = (0, 45°, -180°, 0, 45°, 0): arm stretched out, wrist bent.
q0: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]
qdot0: 0.0
