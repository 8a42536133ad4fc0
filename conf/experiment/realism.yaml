# @package _global_
# The engine under a realistic rig (docs/model.md §13; aofstsm/study/realism.py):
#   aofstsm experiment=realism
# 1. chattering against the control period h_c (state feedback, no noise, dt = 0.1 ms): the
#    steady-state amplitude of s and of s_dot and the chattering index, with least-squares
#    slopes in log-log against Levant's (2003) discrete-time orders for super-twisting;
# 2. the claims under a rig: torque limits from the arm's inverse dynamics, a 14-bit encoder, a
#    one-sample delay, joint friction and a payload picked up at 5 s (docs/model.md §14: needs
#    the plant's friction and payload fields), decided by the claims' rules over paired samples;
# 3. robustness to the events in study.events: the error before and after, the recovery time.
study:
  name: realism
  kind: realism
  title: "The claims under a realistic rig: control period, actuator, encoder"
  chattering:
    control_dt: [1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 2.0e-3, 5.0e-3]
    dt: 1.0e-4
    T: 4.0
    window: 1.0        # steady state: the last `window` seconds of the run [s]
    common: [observer=state, noise=none, "controller.N=[0.5,5.0]"]
    controllers:
      AOFSTSM: [controller=aofstsm]
      STA: [controller=sta]
      boundary-layer SMC: [controller=boundary_layer]
  rig:
    torque_factor: 2.0   # tau_max = factor x the largest inverse-dynamics torque, per joint
    counts_per_rev: 16384  # a 14-bit encoder
    delay: 1             # [control samples]
    # Joint friction by a rule (no measured arm to take it from): Coulomb 5 % of the joint's peak
    # inverse-dynamics torque, viscous 5 % of it at the trajectory's top speed, a Stribeck hump
    # 1.5 x Coulomb at 0.1 rad/s (the LuGre/Stribeck shape of Armstrong-Helouvry, Dupont and
    # Canudas de Wit, Automatica 30(7), 1994).
    friction: {coulomb: 0.05, viscous: 0.05, stribeck: 1.5, v_s: 0.1}
    payload_ratio: 1.0   # a payload of the last link's own mass m2 at its tip ...
    payload_time: 5.0    # ... picked up at this time [s]
    extra: []            # further rig overrides (every run of parts 2 and 3)
  # Part 2: the claims' machinery (aofstsm.study.compare), its rules and statistics.
  samples: 30
  seed: 0
  alpha: 0.05
  bound: 1.0e-2
  band: 2.0
  reruns: {}
  settings:
    as intended: ["controller.N=[0.5,5.0]", "observer.L=1.0e4"]
  comparisons:
    - case: "SF, no noise, rig"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=none]}
      b:
        "FONFTSM (SF)": [controller=fonftsm, observer=state, noise=none]
        "OFSTSM (SF)": [controller=ofstsm, observer=state, noise=none]
        "STA (SF)": [controller=sta, observer=state, noise=none]
        "boundary-layer SMC (SF)": [controller=boundary_layer, observer=state, noise=none]
        "computed-torque PD (SF)": [controller=computed_torque, observer=state, noise=none]
      rules:
        - {claim: "2", metric: convergence_time_j1, effect: difference, censored: true,
           statement: "converges sooner than the comparator on the rig (joint 1)"}
        - {claim: "2", metric: convergence_time_j2, effect: difference, censored: true,
           statement: "converges sooner than the comparator on the rig (joint 2)"}
        - {claim: "2", metric: chattering_hf, precondition: matched,
           statement: "chatters less than the comparator on the rig at matched tracking"}
        - {claim: "C", metric: rmse_after, precondition: tracks,
           statement: "tracks better than the comparator on the rig"}
    # The saturating rig with and without the super-twisting anti-windup (docs/model.md §6).
    - case: "SF, no noise, rig, anti-windup"
      factors: [initial_condition, trajectory, plant]
      a: {"AOFSTSM + anti-windup (SF)": [controller=aofstsm, observer=state, noise=none,
                                         controller.anti_windup=true]}
      b: {"AOFSTSM (SF)": [controller=aofstsm, observer=state, noise=none]}
      rules:
        - {claim: "W", metric: rmse_after, precondition: finishes,
           statement: "the anti-windup tracks better on the saturating rig"}
        - {claim: "W", metric: convergence_time_j2, effect: difference, censored: true,
           statement: "the anti-windup converges sooner on the saturating rig (joint 2)"}
  # Part 3: each event runs every controller of part 1 on the rig (paper's run, "as intended").
  events:
    time: 5.0          # the event's time [s]
    band: 2.0          # recovery: the error stays within band x its level before the event
    window: 2.1        # the level before: max |e| over [time - window, time) [s], one period
                       # of the paper's trajectory (2 pi / 3 s): the error is periodic with it
    common: [observer=state, noise=none, "controller.N=[0.5,5.0]", "observer.L=1.0e4"]
    cases:
      payload pickup: {payload: true}               # the rig's payload, picked up at `time`
      torque pulse: {pulse: 1.0, duration: 0.1}     # tau_max per joint for 0.1 s
