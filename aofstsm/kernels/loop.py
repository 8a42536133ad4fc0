"""The fused step loop and the ``prange`` batch driver (SPEC §2).

This is the one place where the parts meet. Per step k (t_k = k h), from the sample taken at
the start of the step:

1. measure y_k = q_k + noise (noise redrawn every ``noise_hold`` steps, SPEC §3);
2. estimate q̂, q̂̇ (SF: y_k and the true q̇; OF: the differentiator's z0, z1, SPEC §4);
3. q_d, q̇_d, q̈_d (closed form), e = q̂ − q_d, ė = q̂̇ − q̇_d, x = sig(e)^ν;
4. fractional memory: D^{β−1} x_k and D^β x_k (SPEC §5);
5. controller: torque, then Euler updates of η and ς̂, or FONFTSM's K̂2 (SPEC §6);
6. metrics and time series from the true state;
7. the differentiator advances with y_k; the plant advances by RK4 with τ held (SPEC §2);
8. divergence check: non-finite state or |q| > bound stops the run and flags it.

No Python runs per step and nothing is allocated per step: every buffer is allocated once per
run inside the ``prange`` body, so a batch needs no per-run memory beyond the threads' runs.

Every part this loop calls per step (the family switches and what they call: memory, plant and
RK4, differentiator, controller, trajectory, noise, metrics) is ``@njit(inline="always")``, so
Numba inlines it into this loop's IR. Measured (issue 5, 2-core x86-64): a call between
separately compiled functions passes every array as a struct with its reference count, and
inlining took RK4 from 560 to 250 ns per step and the whole step (SOE memory, OF + noise) from
1.25 to 0.95 µs, with bit-identical results; the price is a longer cold compile.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from aofstsm import metrics
from aofstsm._jit import njit, njit_parallel
from aofstsm.controllers.fonftsm import fonftsm_step
from aofstsm.controllers.super_twisting import FONFTSM, K2, controller_step, sig
from aofstsm.fractional.gl import WINDOW, buffer_length, gl_weights, memory_step, weights_length
from aofstsm.kernels import layout as L
from aofstsm.kernels.dynamics import plant_work_length, rk4_step
from aofstsm.noise import seed_state, standard_normal
from aofstsm.observers.red import red_gains, red_step
from aofstsm.trajectories import desired


@njit
def simulate_run(
    r,
    structure,
    n_steps,
    h,
    plant_params,
    run_params,
    run_ints,
    joint_gains,
    observer_params,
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
    (B, len(RUN_INT_NAMES)), ``joint_gains`` (B, n, N_JOINT_GAINS), ``observer_params``
    (B, n, 4), ``initial_state`` (B, n, 2), ``trajectory_params`` (B, n, K) (layout in
    :mod:`aofstsm.trajectories`), ``memory_coeffs`` (B, C) (the memory kind's per-run
    coefficients, see ``layout``; C = 2 M for "soe", 0 otherwise); outputs ``out_metrics``
    (B, n, N_METRICS), ``out_status`` (B,), ``out_t_stop`` (B,) (time the run ended),
    ``out_timeseries``
    (B, n_records, n, N_SIGNALS) with n_records = 0 when time series are off. ``stop_flag``
    (1,) int64: set before the run starts, the run leaves its slot NOT_RUN; set while it runs
    (polled every ``STOP_POLL_STEPS``), it stops as INTERRUPTED at the time reached.
    """
    if stop_flag[0] != 0:
        return
    n = initial_state.shape[1]
    plant_kind = structure[L.K_PLANT]
    trajectory_kind = structure[L.K_TRAJECTORY]
    controller_kind = structure[L.K_CONTROLLER]
    output_feedback = structure[L.K_FEEDBACK] == 1
    red_kind = structure[L.K_DISCRETIZATION]
    memory_kind = structure[L.K_MEMORY]
    caputo = structure[L.K_CAPUTO] == 1
    decimation = structure[L.K_DECIMATION]
    n_records = out_timeseries.shape[1]

    p = plant_params[r]
    traj = trajectory_params[r]
    gains = joint_gains[r]
    beta = run_params[r, L.R_BETA]
    nu = run_params[r, L.R_NU]
    zeta = run_params[r, L.R_ZETA]
    gamma = run_params[r, L.R_GAMMA]
    noise_sigma = run_params[r, L.R_NOISE_SIGMA]
    transient = run_params[r, L.R_TRANSIENT]
    tol = run_params[r, L.R_CONVERGENCE_TOL]
    bound = run_params[r, L.R_DIVERGENCE_BOUND]
    fonftsm = controller_kind == FONFTSM
    # FONFTSM's surface has two fractional terms, sig(e)^γ1 and sig(e)^γ2 (γ2 = ν for AOFSTSM).
    exponent1 = run_params[r, L.R_GAMMA1] if fonftsm else nu
    exponent2 = run_params[r, L.R_GAMMA2]
    rho = run_params[r, L.R_RHO]
    mu = run_params[r, L.R_MU]
    window_length = run_ints[r, L.I_WINDOW]
    n_exact = run_ints[r, L.I_SOE_EXACT]
    coef = memory_coeffs[r]
    noise_hold = run_ints[r, L.I_NOISE_HOLD]

    # Per-run buffers, allocated once (never per step).
    q = np.empty(n)
    qdot = np.empty(n)
    for i in range(n):
        q[i] = initial_state[r, i, 0]
        qdot[i] = initial_state[r, i, 1]
    y = np.empty(n)
    noise = np.zeros(n)
    q_hat = np.empty(n)
    qdot_hat = np.empty(n)
    qddot_hat = np.zeros(n)
    qd = np.empty(n)
    qd_dot = np.empty(n)
    qd_ddot = np.empty(n)
    qdot_prev = np.empty(n)
    x = np.empty(n)
    x_first = np.zeros(n)
    d_int = np.empty(n)
    d_der = np.empty(n)
    prev_int = np.zeros(n)
    n2 = n if fonftsm else 0
    x2 = np.empty(n2)
    x2_first = np.zeros(n2)
    d_int2 = np.zeros(n)
    d_der2 = np.zeros(n)
    prev_int2 = np.zeros(n2)
    k2_hat = np.empty(n)
    tde = np.zeros(n)
    tau = np.zeros(n)
    s = np.zeros(n)
    e_true = np.empty(n)
    eta = np.zeros(n)
    sigma_hat = np.empty((n, 3))
    for i in range(n):
        for c in range(3):
            sigma_hat[i, c] = gains[i, 5 + c]
        k2_hat[i] = gains[i, K2]
        qdot_prev[i] = qdot[i]
    z = np.zeros((n, 3))
    red_c = np.empty((n, 3))
    for i in range(n):
        c0, c1, c2 = red_gains(
            observer_params[r, i, L.O_L],
            observer_params[r, i, L.O_LAMBDA0],
            observer_params[r, i, L.O_LAMBDA1],
            observer_params[r, i, L.O_LAMBDA2],
        )
        red_c[i, 0] = c0
        red_c[i, 1] = c1
        red_c[i, 2] = c2
    n_terms = coef.shape[0] // 2
    hist_length = buffer_length(memory_kind, n_steps, window_length, n_exact, n_terms)
    hist = np.zeros((n, hist_length))
    hist2 = np.zeros((n2, hist_length if fonftsm else 0))
    n_weights = weights_length(memory_kind, n_steps, window_length, n_exact)
    w_int = gl_weights(beta - 1.0, n_weights)
    # Only the window needs D^β's own weights; full and SOE memory use the identity.
    w_der = gl_weights(beta, n_weights if memory_kind == WINDOW else 0)
    scale_int = h ** (1.0 - beta)
    scale_der = h ** (-beta)
    kq = np.empty((4, n))
    kv = np.empty((4, n))
    qs = np.empty(n)
    vs = np.empty(n)
    M = np.empty((n, n))
    work = np.empty(plant_work_length(plant_kind, n))
    acc = np.empty((n, metrics.N_ACC))
    metrics.reset(acc)
    rng = seed_state(run_ints[r, L.I_SEED])

    status = L.STATUS_OK
    n_done = 0
    t = 0.0
    for k in range(n_steps):
        t = k * h
        # A stop request (SIGINT/SIGTERM in the engine's main thread) ends the run here.
        if k % L.STOP_POLL_STEPS == 0 and stop_flag[0] != 0:
            status = L.STATUS_INTERRUPTED
            break
        # 1. Measurement, noise redrawn every noise_hold steps and held in between.
        if noise_sigma > 0.0 and k % noise_hold == 0:
            for i in range(n):
                rng, g = standard_normal(rng)
                noise[i] = noise_sigma * g
        for i in range(n):
            y[i] = q[i] + noise[i]
        # 2. State estimate.
        if output_feedback:
            if k == 0:
                for i in range(n):
                    z[i, 0] = y[i]
            for i in range(n):
                q_hat[i] = z[i, 0]
                qdot_hat[i] = z[i, 1]
                qddot_hat[i] = z[i, 2]
        else:
            for i in range(n):
                q_hat[i] = y[i]
                qdot_hat[i] = qdot[i]
                # Acceleration under the previous torque (used by FONFTSM's TDE).
                qddot_hat[i] = (qdot[i] - qdot_prev[i]) / h
                qdot_prev[i] = qdot[i]
        # 3. Errors and the fractional memory's input.
        desired(trajectory_kind, t, traj, qd, qd_dot, qd_ddot)
        for i in range(n):
            x[i] = sig(q_hat[i] - qd[i], exponent1)
        for i in range(n2):
            x2[i] = sig(q_hat[i] - qd[i], exponent2)
        if caputo:
            if k == 0:
                for i in range(n):
                    x_first[i] = x[i]
                for i in range(n2):
                    x2_first[i] = x2[i]
            for i in range(n):
                x[i] -= x_first[i]
            for i in range(n2):
                x2[i] -= x2_first[i]
        # 4. D^{β−1} x_k and D^β x_k.
        memory_step(
            memory_kind,
            k,
            x,
            hist,
            w_int,
            w_der,
            coef,
            scale_int,
            scale_der,
            h,
            prev_int,
            d_int,
            d_der,
        )
        if fonftsm:
            memory_step(
                memory_kind,
                k,
                x2,
                hist2,
                w_int,
                w_der,
                coef,
                scale_int,
                scale_der,
                h,
                prev_int2,
                d_int2,
                d_der2,
            )
        # 5. Controller.
        finite = True
        for i in range(n):
            e = q_hat[i] - qd[i]
            edot = qdot_hat[i] - qd_dot[i]
            if fonftsm:
                tau_i, s_i, tde_i = fonftsm_step(
                    i,
                    edot,
                    qd_ddot[i],
                    d_int[i],
                    d_der[i],
                    d_int2[i],
                    d_der2[i],
                    qddot_hat[i],
                    tau[i],
                    gains,
                    k2_hat,
                    mu,
                    rho,
                    h,
                )
                tde[i] = tde_i
            else:
                tau_i, s_i = controller_step(
                    controller_kind,
                    i,
                    e,
                    edot,
                    q_hat[i],
                    qdot_hat[i],
                    qd_ddot[i],
                    d_int[i],
                    d_der[i],
                    gains,
                    eta,
                    sigma_hat,
                    zeta,
                    gamma,
                    h,
                )
            tau[i] = tau_i
            s[i] = s_i
            if not math.isfinite(tau_i):
                finite = False
        # 6. Metrics and time series, on the true state.
        for i in range(n):
            e_true[i] = q[i] - qd[i]
        metrics.accumulate(acc, k, t, h, e_true, tau, transient, tol)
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
                row[i, L.S_ETA] = eta[i]
                for c in range(3):
                    row[i, L.S_SIGMA_HAT + c] = sigma_hat[i, c]
                row[i, L.S_TDE] = tde[i]
                row[i, L.S_K2_HAT] = k2_hat[i]
        if not finite:
            status = L.STATUS_DIVERGED
            break
        # 7. Advance the differentiator and the plant.
        if output_feedback:
            for i in range(n):
                red_step(red_kind, z[i], y[i], red_c[i, 0], red_c[i, 1], red_c[i, 2], h)
        rk4_step(plant_kind, p, q, qdot, tau, h, kq, kv, qs, vs, M, work)
        # 8. Divergence: a result, not a crash.
        for i in range(n):
            if not (math.isfinite(q[i]) and math.isfinite(qdot[i]) and abs(q[i]) <= bound):
                status = L.STATUS_DIVERGED
        if status != L.STATUS_OK:
            t = (k + 1) * h
            break

    out_status[r] = status
    out_t_stop[r] = t if status != L.STATUS_OK else n_steps * h
    metrics.finalize(acc, n_done, h, (n_done - 1) * h, out_metrics[r])
    if status != L.STATUS_OK:
        for row_index in range((n_done + decimation - 1) // decimation, n_records):
            out_timeseries[r, row_index, :, :] = np.nan


@njit_parallel
def run_batch(
    structure,
    n_steps,
    h,
    plant_params,
    run_params,
    run_ints,
    joint_gains,
    observer_params,
    initial_state,
    trajectory_params,
    memory_coeffs,
    out_metrics,
    out_status,
    out_t_stop,
    out_timeseries,
    stop_flag,
):
    """Simulate every run of a batch in parallel; see :func:`simulate_run` for the arrays."""
    for r in numba.prange(plant_params.shape[0]):
        simulate_run(
            r,
            structure,
            n_steps,
            h,
            plant_params,
            run_params,
            run_ints,
            joint_gains,
            observer_params,
            initial_state,
            trajectory_params,
            memory_coeffs,
            out_metrics,
            out_status,
            out_t_stop,
            out_timeseries,
            stop_flag,
        )
