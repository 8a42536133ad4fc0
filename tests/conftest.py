"""Shared test settings.

NOTE: Numba's on-disk cache does not notice edits in another module; CI points NUMBA_CACHE_DIR
at a fresh folder (see .ci/run). Developers editing kernels should do the same.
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
