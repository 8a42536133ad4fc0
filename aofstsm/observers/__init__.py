"""Observers: Levant's robust exact differentiator for output feedback (docs/model.md §4)."""

from aofstsm.observers.red import DISCRETIZATIONS, LEVANT_LAMBDAS, differentiate, red_step

#: Feedback modes: state feedback uses measured q and the true q̇; output feedback the RED.
FEEDBACK_KINDS = {"state": 0, "output": 1}

__all__ = ["DISCRETIZATIONS", "FEEDBACK_KINDS", "LEVANT_LAMBDAS", "differentiate", "red_step"]
