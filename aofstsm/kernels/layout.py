"""Column layouts of the kernel's argument and output arrays, written down once.

The engine (config → arrays) and the step loop (arrays → numbers) both index by these names.
"""

#: Per-run float parameters, ``run_params[r, :]``.
RUN_PARAM_NAMES = (
    "beta",
    "nu",
    "zeta",
    "gamma",
    "noise_sigma",
    "transient",
    "convergence_tol",
    "divergence_bound",
    "gamma1",
    "gamma2",
    "rho",
    "mu",
)
(
    R_BETA,
    R_NU,
    R_ZETA,
    R_GAMMA,
    R_NOISE_SIGMA,
    R_TRANSIENT,
    R_CONVERGENCE_TOL,
    R_DIVERGENCE_BOUND,
    R_GAMMA1,
    R_GAMMA2,
    R_RHO,
    R_MU,
) = range(len(RUN_PARAM_NAMES))

#: Per-run integer parameters, ``run_ints[r, :]``.
RUN_INT_NAMES = ("window_length", "noise_hold", "seed", "soe_exact")
I_WINDOW, I_NOISE_HOLD, I_SEED, I_SOE_EXACT = range(len(RUN_INT_NAMES))

#: Per-run memory coefficients, ``memory_coeffs[r, :]``: for memory kind "soe" the tail fit
#: ``[r_0 … r_{M−1}, b_0 … b_{M−1}]`` (:func:`aofstsm.fractional.soe.soe_fit`, M = soe_terms,
#: shared by the kernel call); width 0 for the other kinds.

#: Per-joint differentiator parameters, ``observer_params[r, i, :]``.
OBSERVER_PARAM_NAMES = ("L", "lambda0", "lambda1", "lambda2")
O_L, O_LAMBDA0, O_LAMBDA1, O_LAMBDA2 = range(len(OBSERVER_PARAM_NAMES))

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
)
S_Q, S_QDOT, S_QD, S_Q_HAT, S_QDOT_HAT, S_QDDOT_HAT, S_E, S_S, S_TAU, S_ETA = range(10)
S_SIGMA_HAT = 10  # three columns: sigma_hat_0 .. sigma_hat_2
S_TDE, S_K2_HAT = 13, 14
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

#: Structure tuple, ``structure[:]``: what every run of one kernel call shares.
STRUCTURE_NAMES = (
    "plant",
    "trajectory",
    "controller",
    "feedback",
    "discretization",
    "memory",
    "caputo",
    "decimation",
)
(
    K_PLANT,
    K_TRAJECTORY,
    K_CONTROLLER,
    K_FEEDBACK,
    K_DISCRETIZATION,
    K_MEMORY,
    K_CAPUTO,
    K_DECIMATION,
) = range(len(STRUCTURE_NAMES))
