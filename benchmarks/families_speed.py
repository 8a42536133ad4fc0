"""Steps/s (one thread, best of N kernel calls) of the variants the kernel rewrite was checked on.

Run from a checkout's root, e.g. this one and a ``git archive`` of an earlier commit, alternately:
``python benchmarks/families_speed.py 5`` prints one JSON line (variant → steps/s).
"""

import json
import sys
import time

import numba

from aofstsm import OutputConfig, RunConfig
from aofstsm.config.tree import load_arm
from aofstsm.engine.run import call_kernel, kernel_args

OF_NOISE = {"observer.feedback": "output", "noise.power": 4e-8}
NONIDEAL = {
    "actuator.kind": "limited",
    "actuator.bandwidth": 300.0,
    "actuator.rate_max": 2000.0,
    "actuator.tau_max": 5.0,
    "sensor.kind": "encoder",
    "sensor.counts_per_rev": 2**14,
    "sensor.delay": 1,
}
#: Every non-ideality of docs/model.md §13–§14 at once: NONIDEAL, joint friction (viscous,
#: Coulomb with a Stribeck hump), a 0.5 kg payload picked up at T / 2 and a 2 N·m pulse.
ALL_NONIDEAL = {
    **NONIDEAL,
    "plant.friction_viscous": 0.1,
    "plant.friction_coulomb": 0.2,
    "plant.friction_stribeck": (0.3, 0.1),
    "plant.payload_mass": 0.5,
    "plant.payload_time": 5.0,
    "plant.pulse_amplitude": (2.0, -2.0),
    "plant.pulse_start": 3.0,
    "plant.pulse_duration": 0.5,
}
VARIANTS = {
    "sf_full_T10": {"T": 10.0, "memory.kind": "full"},
    "of_noise_soe_T10": {"T": 10.0, **OF_NOISE, "memory.kind": "soe"},
    "of_noise_window_T10": {"T": 10.0, **OF_NOISE, "memory.kind": "window"},
    "fonftsm_sf_soe_T10": {"T": 10.0, "controller.kind": "fonftsm", "memory.kind": "soe"},
    "planar3_sf_soe_T5": {
        "T": 5.0,
        "plant": "planar3",
        "trajectory.kind": "sines",
        "trajectory.offset": (0.3, -0.4, 0.2),
        "controller.N": (1.99, 0.398, 0.035),
        "memory.kind": "soe",
    },
    # Every non-ideality of docs/model.md §13 on (a 14-bit encoder, one sample late; a motor
    # lag, rate limit and saturation), SF AOFSTSM with SOE memory; with control_dt = 2 dt too.
    "sf_soe_nonideal_T10": {"T": 10.0, "memory.kind": "soe", **NONIDEAL},
    "sf_soe_nonideal_held2_T10": {"T": 10.0, "memory.kind": "soe", "control_dt": 2e-3, **NONIDEAL},
    # ... and the plant's non-idealities (docs/model.md §14) too.
    "sf_soe_all_nonideal_T10": {"T": 10.0, "memory.kind": "soe", **ALL_NONIDEAL},
}


def main(repeats: int) -> dict:
    numba.set_num_threads(1)
    packed = {}
    for name, changes in VARIANTS.items():
        changes = dict(changes)
        plant = changes.pop("plant", None)
        base = RunConfig(plant=load_arm(f"conf/plant/{plant}.yaml")) if plant else RunConfig()
        args = kernel_args([base.replace(**changes, output=OutputConfig(timeseries=False))])
        call_kernel(args)  # compile or load, not timed
        packed[name] = args
    best = {}
    for _ in range(repeats):
        for name, args in packed.items():
            start = time.perf_counter()
            call_kernel(args)
            rate = args.n_steps / (time.perf_counter() - start)
            best[name] = max(best.get(name, 0.0), rate)
    return best


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)))
