# The paper's 2-DOF arm (Table 1, eq. 41).
kind: two_link
m1: 0.1
m2: 0.1
I1: 0.1
I2: 5.0
l1: 1.0
l2: 0.85
g: 9.81
# docs/model.md §1: "textbook" G1 uses cos q1 and conserves energy; the paper prints cos q2
# (set "as_printed" to reproduce it).
gravity: textbook
disturbance_scale: 1.0   # paper's d; 0 turns it off
q0: [0.1, -0.3]
qdot0: 0.0
