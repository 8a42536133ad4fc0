"""Shared test settings.

Kernels are cached per source: the key covers every module a kernel imports and the toolchain
(aofstsm/kernels/cache.py), so an edit anywhere in a kernel's imports recompiles it. CI still
points NUMBA_CACHE_DIR at a fresh folder (see .ci/run), so that it times and tests cold
compilation too.
"""

import pytest

import aofstsm


@pytest.fixture(scope="session")
def compiled():
    """Compile (or load) the batch kernel once per session."""
    return aofstsm.ensure_compiled()


@pytest.fixture
def paper():
    """The paper's default run config (SF AOFSTSM, beta = 0.99, T = 10 s)."""
    return aofstsm.RunConfig()
