"""Fractional memory: Grünwald–Letnikov operators (SPEC §5)."""

from aofstsm.fractional.gl import (
    MEMORY_KINDS,
    gl_operator,
    gl_weights,
    memory_step,
    window_truncation_error,
)

__all__ = ["MEMORY_KINDS", "gl_operator", "gl_weights", "memory_step", "window_truncation_error"]
