"""Column layouts of the kernel's argument and output arrays, written down once.

The engine (config → arrays) and the step loop (arrays → numbers) both index by these names.
"""

#: Per-run float parameters, ``run_params[r, :]`` (the members' own parameters are in
#: ``controller_params``, ``observer_params``, ``trajectory_params`` and ``plant_params``).
RUN_PARAM_NAMES = (
    "beta",
    "noise_sigma",
    "transient",
    "convergence_tol",
    "divergence_bound",
    "payload_time",
    "pulse_start",
    "pulse_end",
    "chattering_cutoff",
)
R_BETA, R_NOISE_SIGMA, R_TRANSIENT, R_CONVERGENCE_TOL, R_DIVERGENCE_BOUND = range(5)
#: The payload's pickup time and the pulse's window [start, end) [s] (docs/model.md §14; read
#: only by kernels generated with a payload or a pulse).
R_PAYLOAD_TIME, R_PULSE_START, R_PULSE_END = range(5, 8)
#: The high-pass filter's cutoff f_c [Hz] of the ``chattering_hf`` metric (docs/model.md §8).
R_CHATTERING_CUTOFF = 8

#: Per-run integer parameters, ``run_ints[r, :]``.
RUN_INT_NAMES = ("window_length", "noise_hold", "seed", "soe_exact", "substeps")
I_WINDOW, I_NOISE_HOLD, I_SEED, I_SOE_EXACT, I_SUBSTEPS = range(len(RUN_INT_NAMES))
#: ``substeps``: plant steps per control sample, m = control_dt / dt (read only by kernels
#: generated with ``HELD = True``, docs/model.md §13).

#: Per-run memory coefficients, ``memory_coeffs[r, :]``: for memory kind "soe" the tail fit
#: ``[r_0 … r_{M−1}, b_0 … b_{M−1}]`` (:func:`aofstsm.fractional.soe.soe_fit`, M = soe_terms,
#: shared by the kernel call); width 0 for the other kinds.

#: Per-joint member parameters, ``controller_params[r, i, :]``, ``observer_params[r, i, :]``:
#: each member's packed rows (:func:`aofstsm.family.pack_params`, the observers' ``pack``).

#: Per-joint initial state, ``initial_state[r, i, :]``.
INITIAL_STATE_NAMES = ("q0", "qdot0")

#: Time-series signals, ``timeseries[r, sample, joint, :]``.
SIGNAL_NAMES = (
    "q",
    "qdot",
    "q_d",
    "q_hat",
    "qdot_hat",
    "qddot_hat",
    "e",
    "s",
    "tau",
    "eta",
    "sigma_hat_0",
    "sigma_hat_1",
    "sigma_hat_2",
    "tde",
    "k2_hat",
    "tau_cmd",
    "y",
)
S_Q, S_QDOT, S_QD, S_Q_HAT, S_QDOT_HAT, S_QDDOT_HAT, S_E, S_S, S_TAU, S_ETA = range(10)
S_SIGMA_HAT = 10  # three columns: sigma_hat_0 .. sigma_hat_2
S_TDE, S_K2_HAT = 13, 14
#: The commanded torque τc (``tau`` is the applied one) and the measurement y the controller and
#: observer got (docs/model.md §12).
S_TAU_CMD, S_Y = 15, 16
N_SIGNALS = len(SIGNAL_NAMES)

#: Run status codes. The engine fills ``out_status`` with NOT_RUN (never with OK): a run writes
#: OK only when it completed every step, so a slot that no run wrote reads as not run.
STATUS_NOT_RUN, STATUS_OK, STATUS_DIVERGED, STATUS_INTERRUPTED, STATUS_FAILED = -1, 0, 1, 2, 3
STATUS_NAMES = {
    STATUS_NOT_RUN: "not_run",
    STATUS_OK: "ok",
    STATUS_DIVERGED: "diverged",
    STATUS_INTERRUPTED: "interrupted",
    STATUS_FAILED: "failed",
}
#: A run polls the stop flag (``stop_flag[0] != 0``) every this many steps (a power of two).
STOP_POLL_STEPS = 1024

#: Structure, ``structure[:]``: the run-time switches every run of one kernel call shares (the
#: plant, trajectory and memory kind are compile-time choices of the generated kernel; the
#: controller and observer are the index of the run's member among the kernel's).
STRUCTURE_NAMES = ("caputo", "decimation", "controller", "observer")
K_CAPUTO, K_DECIMATION, K_CONTROLLER, K_OBSERVER = range(len(STRUCTURE_NAMES))
