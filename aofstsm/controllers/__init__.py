"""Controllers: AOFSTSM and OFSTSM (SPEC §6)."""

from aofstsm.controllers.super_twisting import (
    CONTROLLER_KINDS,
    JOINT_GAIN_NAMES,
    controller_step,
    sliding_surface,
)

__all__ = ["CONTROLLER_KINDS", "JOINT_GAIN_NAMES", "controller_step", "sliding_surface"]
