# Sum of sines per joint: q_d,i = offset_i + sum_k A_ik sin(w_ik t + phi_ik), any n joints.
# Each of amplitude, frequency [rad/s], phase [rad] is a number (all joints, one term), a list
# of n numbers (one term per joint) or a list of n lists (several terms per joint).
kind: sines
offset: 0.0
amplitude: 0.2
frequency: 1.0
phase: 0.0
