"""Run metrics accumulated inside the step loop (docs/model.md §8).

Per joint, over the samples t_k = k h of the run (true tracking error e = q − q_d):

===================  ==========================================================================
name                 definition
===================  ==========================================================================
rmse                 sqrt(mean e²) over the whole run
rmse_after           sqrt(mean e²) over t ≥ transient (default 1 s)
iae, ise, itae       Σ |e| h, Σ e² h, Σ t |e| h
max_abs_e_after      max |e| over t ≥ transient
convergence_time     first t after which |e| stays below ``convergence_tol``; NaN if never
control_effort       Σ τ² h (∫ τ² dt)
peak_torque          max |τ|
chattering           Σ |τ_k − τ_{k−1}| / T (torque total variation per second; not of z2)
peak_torque_cmd      max |τc|, the torque the controller commanded (docs/model.md §12)
saturated_fraction   fraction of the samples in which the actuator saturated (docs/model.md §12)
chattering_hf        sqrt(mean τ_hp²) over t ≥ transient, τ_hp = τ through a second-order
                     Butterworth high-pass filter at ``metrics.chattering_cutoff`` (50 Hz)
===================  ==========================================================================

τ is the torque applied to the plant (the actuator member's output): with the ideal actuator
τ = τc, so peak_torque_cmd = peak_torque and saturated_fraction = 0.

Overall values (:func:`overall`) combine the joints: RMS of the joints' RMSE, sums for the
integrals, effort and chattering, the mean for saturated_fraction (the fraction of all joint
samples), the RMS of the joints' chattering_hf, maxima for the rest.
"""

from __future__ import annotations

import math

import numpy as np

from aofstsm._jit import njit

METRIC_NAMES = (
    "rmse",
    "rmse_after",
    "iae",
    "ise",
    "itae",
    "max_abs_e_after",
    "convergence_time",
    "control_effort",
    "peak_torque",
    "chattering",
    "peak_torque_cmd",
    "saturated_fraction",
    "chattering_hf",
)
N_METRICS = len(METRIC_NAMES)
(
    RMSE,
    RMSE_AFTER,
    IAE,
    ISE,
    ITAE,
    MAX_E_AFTER,
    CONVERGENCE_TIME,
    EFFORT,
    PEAK_TAU,
    CHATTERING,
    PEAK_TAU_CMD,
    SATURATED_FRACTION,
    CHATTERING_HF,
) = range(N_METRICS)

# Accumulator layout (per joint).
(
    A_SUM_E2,
    A_SUM_E2_AFTER,
    A_N_AFTER,
    A_IAE,
    A_ITAE,
    A_MAX_E_AFTER,
    A_LAST_VIOLATION,
    A_EFFORT,
    A_PEAK_TAU,
    A_TV_TAU,
    A_PREV_TAU,
    A_PEAK_TAU_CMD,
    A_N_SATURATED,
    A_HP_S1,
    A_HP_S2,
    A_SUM_HP2_AFTER,
) = range(16)
N_ACC = 16

#: How the overall value of each metric combines the joints.
_COMBINE = {
    "rmse": "rms",
    "rmse_after": "rms",
    "iae": "sum",
    "ise": "sum",
    "itae": "sum",
    "max_abs_e_after": "max",
    "convergence_time": "max",
    "control_effort": "sum",
    "peak_torque": "max",
    "chattering": "sum",
    "peak_torque_cmd": "max",
    "saturated_fraction": "mean",
    "chattering_hf": "rms",
}


@njit(inline="always")
def highpass_coeffs(cutoff, h):
    """The ``chattering_hf`` filter's biquad coefficients ``(b0, a1, a2)`` (docs/model.md §8).

    The second-order Butterworth high-pass H(s) = s² / (s² + √2 ω_c s + ω_c²), discretised by
    the bilinear transform with the cutoff pre-warped, K = tan(π f_c h), so that the discrete
    filter's gain at f_c is exactly 1/√2:

        H(z) = b0 (1 − 2 z⁻¹ + z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²),
        b0 = 1 / (1 + √2 K + K²), a1 = 2 (K² − 1) b0, a2 = (1 − √2 K + K²) b0.

    ``cutoff`` [Hz] must lie in (0, 1/(2h)) (validate() refuses the rest). A tuple of floats:
    the kernel computes it once per run and allocates nothing.
    """
    K = math.tan(math.pi * cutoff * h)
    KK = K * K
    b0 = 1.0 / (1.0 + math.sqrt(2.0) * K + KK)
    return (b0, 2.0 * (KK - 1.0) * b0, (1.0 - math.sqrt(2.0) * K + KK) * b0)


@njit(inline="always")
def accumulate(acc, k, t, h, e, tau, transient, tol, hp):
    """Fold sample k (errors ``e`` and torques ``tau``, each (n,)) into ``acc`` (n, N_ACC).

    ``hp``: the high-pass filter's :func:`highpass_coeffs`, run on τ every plant step.
    """
    b0, a1, a2 = hp
    n = e.shape[0]
    after = t >= transient - 0.5 * h
    for i in range(n):
        ei = e[i]
        ae = abs(ei)
        acc[i, A_SUM_E2] += ei * ei
        acc[i, A_IAE] += ae * h
        acc[i, A_ITAE] += t * ae * h
        if after:
            acc[i, A_SUM_E2_AFTER] += ei * ei
            acc[i, A_N_AFTER] += 1.0
            if ae > acc[i, A_MAX_E_AFTER]:
                acc[i, A_MAX_E_AFTER] = ae
        if not ae < tol:
            acc[i, A_LAST_VIOLATION] = t
        ti = tau[i]
        acc[i, A_EFFORT] += ti * ti * h
        if abs(ti) > acc[i, A_PEAK_TAU]:
            acc[i, A_PEAK_TAU] = abs(ti)
        if k > 0:
            acc[i, A_TV_TAU] += abs(ti - acc[i, A_PREV_TAU])
        else:
            # The filter starts at rest on τ_0 (its steady state for a constant input, output
            # 0): a zero state would read the step from 0 to τ_0 as high-frequency torque.
            acc[i, A_HP_S1] = -b0 * ti
            acc[i, A_HP_S2] = b0 * ti
        acc[i, A_PREV_TAU] = ti
        # High-pass biquad, transposed direct form II (b1 = −2 b0, b2 = b0).
        y = b0 * ti + acc[i, A_HP_S1]
        acc[i, A_HP_S1] = -2.0 * b0 * ti - a1 * y + acc[i, A_HP_S2]
        acc[i, A_HP_S2] = b0 * ti - a2 * y
        if after:
            acc[i, A_SUM_HP2_AFTER] += y * y


@njit(inline="always")
def accumulate_actuator(acc, tau_cmd, saturated):
    """Fold one control sample's commanded torques and saturation flags (1.0 or 0.0, each (n,))
    into ``acc``: only kernels with a non-ideal actuator call it."""
    for i in range(tau_cmd.shape[0]):
        if abs(tau_cmd[i]) > acc[i, A_PEAK_TAU_CMD]:
            acc[i, A_PEAK_TAU_CMD] = abs(tau_cmd[i])
        acc[i, A_N_SATURATED] += saturated[i]


@njit
def reset(acc):
    for i in range(acc.shape[0]):
        for a in range(N_ACC):
            acc[i, a] = 0.0
        acc[i, A_LAST_VIOLATION] = -1.0


@njit
def finalize(acc, n_done, h, last_t, out, actuated, n_control):
    """Turn accumulators over ``n_done`` samples into metrics ``out`` (n, N_METRICS).

    ``actuated``: whether the kernel has a non-ideal actuator (which accumulated the commanded
    torque and ``n_control`` control samples' saturation flags); else τc = τ.
    """
    n = acc.shape[0]
    for i in range(n):
        out[i, RMSE] = math.sqrt(acc[i, A_SUM_E2] / n_done) if n_done > 0 else math.nan
        n_after = acc[i, A_N_AFTER]
        out[i, RMSE_AFTER] = (
            math.sqrt(acc[i, A_SUM_E2_AFTER] / n_after) if n_after > 0 else math.nan
        )
        out[i, IAE] = acc[i, A_IAE]
        out[i, ISE] = acc[i, A_SUM_E2] * h
        out[i, ITAE] = acc[i, A_ITAE]
        out[i, MAX_E_AFTER] = acc[i, A_MAX_E_AFTER] if n_after > 0 else math.nan
        last = acc[i, A_LAST_VIOLATION]
        if last < 0.0:
            out[i, CONVERGENCE_TIME] = 0.0
        elif last >= last_t - 0.5 * h:
            out[i, CONVERGENCE_TIME] = math.nan
        else:
            out[i, CONVERGENCE_TIME] = last + h
        out[i, EFFORT] = acc[i, A_EFFORT]
        out[i, PEAK_TAU] = acc[i, A_PEAK_TAU]
        duration = n_done * h
        out[i, CHATTERING] = acc[i, A_TV_TAU] / duration if duration > 0 else math.nan
        if actuated:
            out[i, PEAK_TAU_CMD] = acc[i, A_PEAK_TAU_CMD]
            out[i, SATURATED_FRACTION] = (
                acc[i, A_N_SATURATED] / n_control if n_control > 0 else math.nan
            )
        else:
            out[i, PEAK_TAU_CMD] = acc[i, A_PEAK_TAU]
            out[i, SATURATED_FRACTION] = 0.0 if n_done > 0 else math.nan
        out[i, CHATTERING_HF] = (
            math.sqrt(acc[i, A_SUM_HP2_AFTER] / n_after) if n_after > 0 else math.nan
        )


def overall(per_joint):
    """Combine per-joint metrics (..., n, N_METRICS) into overall values (..., N_METRICS)."""
    per_joint = np.asarray(per_joint)
    out = np.empty(per_joint.shape[:-2] + (N_METRICS,))
    for m, name in enumerate(METRIC_NAMES):
        col = per_joint[..., m]
        how = _COMBINE[name]
        if how == "rms":
            out[..., m] = np.sqrt(np.mean(col * col, axis=-1))
        elif how == "sum":
            out[..., m] = np.sum(col, axis=-1)
        elif how == "mean":
            out[..., m] = np.mean(col, axis=-1)
        else:
            out[..., m] = np.max(col, axis=-1)
    return out
