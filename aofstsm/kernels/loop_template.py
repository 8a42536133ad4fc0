"""The fused step loop (model §2): the template of every kernel.

:mod:`aofstsm.kernels.codegen` writes one copy of this file per chosen member set (controller,
observer, trajectory, plant, memory kind): it replaces the ``# constant:`` lines by the choice's
constants and the ``# <block>`` … ``# </block>`` blocks by the lines the members' declarations
ask for (the ``members`` block: the imports of the chosen plant's and trajectory's functions;
the ``dispatch`` block: one branch per controller and observer of the kernel). This file names
no member: the code generator supplies every member import, and its blocks hold placeholders
(a valid module that ``ruff`` checks; the engine never imports it). Each copy is compiled with
``cache=True`` on its own, so a call compiles only the members it uses, and a user's member
gets its own fast, cached kernel.

Per step k (t_k = k h), from the sample taken at the start of the step:

1. measure y_k = q_k + noise (noise redrawn every ``noise_hold`` steps, docs/model.md §3);
2. estimate q̂, q̂̇, q̂̈ (the observer member: SF, or the differentiator, docs/model.md §4);
3. q_d, q̇_d, q̈_d (the trajectory member), the memory inputs x = sig(e)^p (docs/model.md §5);
4. fractional memory: D^{β−1} x_k and D^β x_k of every input (docs/model.md §5);
5. controller member: torque and its state's Euler update (docs/model.md §6); a member that declares
   ``MODEL = True`` gives the outer-loop acceleration v instead, and the loop forms
   τ = M(q̂) v + C q̂̇ + G + d from the plant member's ``terms`` at (q̂, q̂̇) (the ``model``
   blocks, generated only into kernels that hold such a member);
6. metrics and time series from the true state;
7. the observer advances with y_k; the plant advances by RK4 with τ held (docs/model.md §2);
8. divergence check: non-finite state or |q| > bound stops the run and flags it;

Steps 1–5 run once per control sample (every m = control_dt / dt steps, docs/model.md §13) with
the control period h_c; the torque is held over the m plant steps in between. Only a kernel
generated with ``HELD = True`` has m > 1: in the others the test folds away and the loop is the
one above. A non-ideal actuator or sensor member adds its code to steps 1 and 5 (the
``actuator`` and ``sensor`` blocks; the ideal ones add none).

and every ``STOP_POLL_STEPS`` steps the run reads ``stop_flag[0]``: when set it stops, flagged
interrupted (``kernels/layout.py``'s status codes; OK only when every step ran).

No Python runs per step and nothing is allocated per step: every buffer is allocated once per
run, at the top of :func:`simulate_run`. The loop is compiled ``nogil``: the batch driver
(:mod:`aofstsm.kernels.batch`) calls it once per run from a pool of threads. Every part called
per step is ``@njit(inline="always")`` (the serial plant and the sines trajectory excepted:
large, and called), so Numba inlines it into this loop's IR: a call between separately compiled
functions passes every array as a struct with its reference count
(inlining took RK4 from 560 to 250 ns per step, benchmarks/README.md).
"""

from __future__ import annotations

import math

import numpy as np

from aofstsm import metrics
from aofstsm._jit import njit
from aofstsm.fractional.gl import buffer_length, gl_weights, memory_step, weights_length
from aofstsm.kernels import layout as L
from aofstsm.kernels.dynamics import cholesky_solve
from aofstsm.maths import sig
from aofstsm.noise import seed_state, standard_normal

# <members>
# The chosen plant's and trajectory's functions, imported here by the code generator (it
# supplies every member import: this file imports none). Placeholders, so that ruff checks it.
plant_terms = plant_work_length = desired = None
# </members>

# <member imports>
# (a kernel with a non-ideal actuator or sensor imports its functions here)
# </member imports>

MEMORY_KIND = 0  # constant: memory kind (aofstsm.fractional.gl: FULL, WINDOW, SOE)
WINDOW_KIND = 1  # constant: aofstsm.fractional.gl.WINDOW
ACTUATED = False  # constant: the actuator is not ideal (its accumulated metrics are read)
HELD = False  # constant: the control period is a multiple m > 1 of dt (run_ints' substeps)
#: Mixed into the run's seed for a sensor member's own N(0, 1) stream (family.py's ``DRAWS``).
SENSOR_STREAM = 0x2545F4914F6CDD1D

# The controllers and observers of this kernel, selected at run time by structure[K_CONTROLLER]
# and structure[K_OBSERVER] (one member each here; a batch of several compiles their union into
# one kernel, so that a study pays one compilation). Sizes per kind: memory inputs (MEMORY) and
# state (STATE) of the controller, state (STATE_SIZE) of the observer.
# <dispatch>
# (the code generator writes one branch per controller and observer of the kernel here, each
# calling its member's contract functions; placeholders, so that ruff checks this file)
controller_sizes = controller_init = controller_step = None
observer_size = observer_init = observer_estimate = observer_advance = None
# </dispatch>


@njit(inline="always")
def forward_dynamics(p, q, qdot, tau, qddot, M, work):
    """q̈ = M(q)⁻¹ (τ − C q̇ − G − d), written into ``qddot`` (docs/model.md §1, eq. 7)."""
    plant_terms(p, q, qdot, M, qddot, work)
    # <friction>
    # (a kernel with joint friction adds F(q̇) to the bias here, docs/model.md §14)
    # </friction>
    for i in range(q.shape[0]):
        qddot[i] = tau[i] - qddot[i]
    cholesky_solve(M, qddot)


@njit(inline="always")
def rk4_step(p, q, qdot, tau, h, kq, kv, qs, vs, M, work):
    """Classic RK4 over one step with τ held (zero-order hold), in place on ``q``, ``qdot``."""
    n = q.shape[0]
    for stage in range(4):
        if stage == 0:
            for i in range(n):
                qs[i] = q[i]
                vs[i] = qdot[i]
        else:
            c = 0.5 * h if stage < 3 else h
            for i in range(n):
                qs[i] = q[i] + c * kq[stage - 1, i]
                vs[i] = qdot[i] + c * kv[stage - 1, i]
        for i in range(n):
            kq[stage, i] = vs[i]
        forward_dynamics(p, qs, vs, tau, kv[stage], M, work)
    for i in range(n):
        q[i] += h / 6.0 * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
        qdot[i] += h / 6.0 * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])


@njit
def simulate_run(
    r,
    structure,
    n_steps,
    h,
    plant_params,
    run_params,
    run_ints,
    controller_params,
    observer_params,
    actuator_params,
    sensor_params,
    initial_state,
    trajectory_params,
    memory_coeffs,
    out_metrics,
    out_status,
    out_t_stop,
    out_timeseries,
    stop_flag,
):
    """Simulate run ``r`` of the batch and write only its own output slots.

    Shapes: ``plant_params`` (B, P), ``run_params`` (B, len(RUN_PARAM_NAMES)), ``run_ints``
    (B, len(RUN_INT_NAMES)), ``controller_params`` (B, n, Pc), ``observer_params``
    (B, n, Po), ``actuator_params`` (B, n, Pa) and ``sensor_params`` (B, n, Ps) (the members'
    packed rows), ``initial_state`` (B, n, 2), ``trajectory_params``
    (B, n, K), ``memory_coeffs`` (B, C) (C = 2 M for "soe", 0 otherwise); outputs
    ``out_metrics`` (B, n, N_METRICS), ``out_status`` (B,) (filled with STATUS_NOT_RUN by the
    caller), ``out_t_stop`` (B,) (time the run ended), ``out_timeseries`` (B, n_records, n,
    N_SIGNALS) with n_records = 0 when time series are off; ``stop_flag`` (1,) int64.
    """
    if stop_flag[0] != 0:
        return
    n = initial_state.shape[1]
    caputo = structure[L.K_CAPUTO] == 1
    ckind = structure[L.K_CONTROLLER]
    okind = structure[L.K_OBSERVER]
    decimation = structure[L.K_DECIMATION]
    n_records = out_timeseries.shape[1]

    p = plant_params[r]
    traj = trajectory_params[r]
    cp = controller_params[r]
    op = observer_params[r]
    beta = run_params[r, L.R_BETA]
    noise_sigma = run_params[r, L.R_NOISE_SIGMA]
    transient = run_params[r, L.R_TRANSIENT]
    tol = run_params[r, L.R_CONVERGENCE_TOL]
    bound = run_params[r, L.R_DIVERGENCE_BOUND]
    # The chattering_hf metric's high-pass biquad, designed once per run (docs/model.md §8).
    hp = metrics.highpass_coeffs(run_params[r, L.R_CHATTERING_CUTOFF], h)
    window_length = run_ints[r, L.I_WINDOW]
    n_exact = run_ints[r, L.I_SOE_EXACT]
    coef = memory_coeffs[r]
    noise_hold = run_ints[r, L.I_NOISE_HOLD]
    # The control period h_c = m h: the controller, observer, sensor, actuator and fractional
    # memory run once per m plant steps (docs/model.md §13); m = 1 unless HELD.
    substeps = run_ints[r, L.I_SUBSTEPS] if HELD else 1
    hc = h * substeps if HELD else h
    n_control = (n_steps + substeps - 1) // substeps if HELD else n_steps

    # Per-run buffers, allocated once (never per step).
    q = np.empty(n)
    qdot = np.empty(n)
    for i in range(n):
        q[i] = initial_state[r, i, 0]
        qdot[i] = initial_state[r, i, 1]
    y = np.empty(n)
    # The velocity the observer gets: the true q̇ unless the sensor delays it.
    qdot_seen = qdot
    noise = np.zeros(n)
    q_hat = np.empty(n)
    qdot_hat = np.empty(n)
    qddot_hat = np.zeros(n)
    qd = np.empty(n)
    qd_dot = np.empty(n)
    qd_ddot = np.empty(n)
    # Memory channels: input j of joint i is channel j n + i.
    n_memory, n_controller_state = controller_sizes(ckind)
    n_channels = n_memory * n
    x = np.zeros(n_channels)
    x_first = np.zeros(n_channels)
    d_int = np.zeros(n_channels)
    d_der = np.zeros(n_channels)
    prev_int = np.zeros(n_channels)
    tau = np.zeros(n)
    s = np.zeros(n)
    e_true = np.empty(n)
    cstate = np.zeros((n, n_controller_state))
    ostate = np.zeros((n, observer_size(okind)))
    for i in range(n):
        controller_init(ckind, cp[i], cstate[i])
    n_terms = coef.shape[0] // 2
    hist_length = buffer_length(MEMORY_KIND, n_control, window_length, n_exact, n_terms)
    hist = np.zeros((n_channels, hist_length))
    n_weights = weights_length(MEMORY_KIND, n_control, window_length, n_exact)
    w_int = gl_weights(beta - 1.0, n_weights)
    # Only the window needs D^β's own weights; full and SOE memory use the identity.
    w_der = gl_weights(beta, n_weights if MEMORY_KIND == WINDOW_KIND else 0)
    scale_int = hc ** (1.0 - beta)
    scale_der = hc ** (-beta)
    kq = np.empty((4, n))
    kv = np.empty((4, n))
    qs = np.empty(n)
    vs = np.empty(n)
    M = np.empty((n, n))
    work = np.empty(plant_work_length(n))
    # <sensor buffers>
    # (a kernel with a non-ideal sensor allocates its history and qdot_seen here)
    # </sensor buffers>
    # <actuator buffers>
    # (a kernel with a non-ideal actuator allocates tau_cmd, saturated and its state here)
    # </actuator buffers>
    # <plant buffers>
    # (a kernel with a payload or a pulse: its own copy of the plant row, the pickup time, the
    # pulse's window and the pulsed torque here, docs/model.md §14)
    # </plant buffers>
    # <model buffers>
    # (a kernel with a MODEL controller allocates model_M, model_bias, model_v here)
    # </model buffers>
    acc = np.empty((n, metrics.N_ACC))
    metrics.reset(acc)
    rng = seed_state(run_ints[r, L.I_SEED])

    status = L.STATUS_NOT_RUN
    n_done = 0
    n_control_done = 0
    kc = 0
    finite = True
    t = 0.0
    for k in range(n_steps):
        t = k * h
        if k % L.STOP_POLL_STEPS == 0 and k > 0 and stop_flag[0] != 0:
            status = L.STATUS_INTERRUPTED
            break
        # <payload>
        # (a kernel with a payload: the row with it replaces the plant's at the first t >= t_p)
        # </payload>
        # 1. Measurement, noise redrawn every noise_hold steps and held in between.
        if noise_sigma > 0.0 and k % noise_hold == 0:
            for i in range(n):
                rng, g = standard_normal(rng)
                noise[i] = noise_sigma * g
        # 1.–5. once per control sample kc (every m-th step; every step unless HELD).
        if not HELD or k % substeps == 0:
            kc = k // substeps if HELD else k
            for i in range(n):
                y[i] = q[i] + noise[i]
            # <sensor>
            # (a kernel with a non-ideal sensor: y, qdot_seen = its measure(...) here)
            # </sensor>
            # 2. State estimate.
            if kc == 0:
                for i in range(n):
                    observer_init(okind, op[i], ostate[i], y[i], qdot_seen[i])
            for i in range(n):
                est_q, est_v, est_a = observer_estimate(
                    okind, op[i], ostate[i], y[i], qdot_seen[i], hc
                )
                q_hat[i] = est_q
                qdot_hat[i] = est_v
                qddot_hat[i] = est_a
            # 3. Errors and the fractional memory's inputs.
            desired(t, traj, qd, qd_dot, qd_ddot)
            for i in range(n):
                # <memory inputs>
                if ckind == 0:
                    x[0 * n + i] = sig(q_hat[i] - qd[i], cp[i, 8])
                # </memory inputs>
            if caputo:
                if kc == 0:
                    for c in range(n_channels):
                        x_first[c] = x[c]
                for c in range(n_channels):
                    x[c] -= x_first[c]
            # 4. D^{β−1} x_k and D^β x_k.
            memory_step(
                MEMORY_KIND,
                kc,
                x,
                hist,
                w_int,
                w_der,
                coef,
                scale_int,
                scale_der,
                hc,
                prev_int,
                d_int,
                d_der,
            )
            # 5. Controller (a MODEL controller's step gives v; τ = M(q̂) v + bias(q̂, q̂̇) below).
            # <model terms>
            # (a kernel with a MODEL controller: plant_terms(p, q_hat, qdot_hat, model_M, …) here)
            # </model terms>
            finite = True
            for i in range(n):
                e = q_hat[i] - qd[i]
                edot = qdot_hat[i] - qd_dot[i]
                tau_i, s_i = controller_step(
                    ckind,
                    cp[i],
                    cstate[i],
                    e,
                    edot,
                    q_hat[i],
                    qdot_hat[i],
                    qddot_hat[i],
                    qd_ddot[i],
                    d_int,
                    d_der,
                    i,
                    n,
                    tau[i],
                    hc,
                )
                tau[i] = tau_i
                s[i] = s_i
                if not math.isfinite(tau_i):
                    finite = False
            # <model torque>
            # (a kernel with a MODEL controller: τ = model_M v + model_bias here)
            # </model torque>
            # <actuator>
            # (a kernel with a non-ideal actuator: tau_cmd = tau; tau = its apply(...) here)
            # </actuator>
            # <actuator metrics>
            # (a kernel with a non-ideal actuator: metrics.accumulate_actuator(...) here)
            # </actuator metrics>
            for i in range(n):
                observer_advance(okind, op[i], ostate[i], y[i], hc)
            n_control_done += 1
        elif HELD:
            # Between control samples: the held torque, and q_d for the metrics' true error.
            desired(t, traj, qd, qd_dot, qd_ddot)
        # 6. Metrics and time series, on the true state.
        for i in range(n):
            e_true[i] = q[i] - qd[i]
        metrics.accumulate(acc, k, t, h, e_true, tau, transient, tol, hp)
        n_done = k + 1
        if n_records > 0 and k % decimation == 0:
            row = out_timeseries[r, k // decimation]
            for i in range(n):
                row[i, L.S_Q] = q[i]
                row[i, L.S_QDOT] = qdot[i]
                row[i, L.S_QD] = qd[i]
                row[i, L.S_Q_HAT] = q_hat[i]
                row[i, L.S_QDOT_HAT] = qdot_hat[i]
                row[i, L.S_QDDOT_HAT] = qddot_hat[i]
                row[i, L.S_E] = e_true[i]
                row[i, L.S_S] = s[i]
                row[i, L.S_TAU] = tau[i]
                row[i, L.S_Y] = y[i]
                # <record command>
                row[i, L.S_TAU_CMD] = tau[i]
                # </record command>
                # <record state>
                if ckind == 0:
                    row[i, L.S_ETA] = cstate[i, 0]
                    row[i, L.S_SIGMA_HAT + 0] = cstate[i, 1]
                    row[i, L.S_SIGMA_HAT + 1] = cstate[i, 2]
                    row[i, L.S_SIGMA_HAT + 2] = cstate[i, 3]
                # </record state>
        if not finite:
            status = L.STATUS_DIVERGED
            break
        # 7. Advance the plant (the observer advanced with its sample above).
        # <plant step>
        rk4_step(p, q, qdot, tau, h, kq, kv, qs, vs, M, work)
        # </plant step>
        # 8. Divergence: a result, not a crash.
        for i in range(n):
            if not (math.isfinite(q[i]) and math.isfinite(qdot[i]) and abs(q[i]) <= bound):
                status = L.STATUS_DIVERGED
        if status != L.STATUS_NOT_RUN:
            t = (k + 1) * h
            break

    if status == L.STATUS_NOT_RUN and n_done == n_steps:
        status = L.STATUS_OK
        t = n_steps * h
    out_status[r] = status
    out_t_stop[r] = t
    metrics.finalize(acc, n_done, h, (n_done - 1) * h, out_metrics[r], ACTUATED, n_control_done)
    if status != L.STATUS_OK:
        for row_index in range((n_done + decimation - 1) // decimation, n_records):
            out_timeseries[r, row_index, :, :] = np.nan
