# Minimum-jerk point to point (Flash & Hogan 1985), any n joints: from start to goal over
# [t_start, t_start + duration] [s], at rest at both ends.
kind: min_jerk
start: 0.0
goal: 0.5
t_start: 0.0
duration: 2.0
