# Proposed method (eqs. 12, 30, 31, 18, 34), paper Sect. 5.1 gains.
# docs/model.md §6: torque is tau = N u (the paper writes N twice in eqs. 16-17, 30).
kind: aofstsm
beta: 0.99
nu: 0.8
k1_bar: 0.1
k2_bar: 60.0
k1: 20.0
k2: 10.0
N: 0.1
zeta: 2.0
gamma: 0.01
sigma_hat0: [2.0, 2.0, 2.0]
# Super-twisting members (aofstsm, ofstsm, sta): hold eta while the actuator falls short of the
# command in the direction of eta's step (docs/model.md §6); false as in the paper.
anti_windup: false
# FONFTSM-only settings (unused by this controller; see fonftsm.yaml)
gamma1: 1.5
gamma2: null
rho: 0.5
mu: null
