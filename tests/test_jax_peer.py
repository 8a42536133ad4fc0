"""The JAX peer (benchmarks/jax_peer.py) runs the engine's closed loop: same metrics."""

import numpy as np
import pytest

import aofstsm
from aofstsm import RunConfig

pytest.importorskip("jax")
from benchmarks.jax_peer import PEER_METRICS, simulate_jax  # noqa: E402

OF_NOISE = {"observer.feedback": "output", "noise.power": 4e-8}


@pytest.mark.parametrize(
    "changes",
    [{}, OF_NOISE, {**OF_NOISE, "controller.beta": 0.5, "controller.kind": "ofstsm", "seed": 3}],
)
def test_jax_peer_gives_the_engines_metrics(compiled, changes):
    # The peer sums the full GL memory; the engine's full memory is the same sum (other order).
    config = RunConfig(T=1.5).replace(**{"memory.kind": "full", **changes})
    run = aofstsm.simulate(config)
    peer = simulate_jax(config)
    assert run.status == "ok" and peer["finite"][0]
    for name in PEER_METRICS:
        engine = np.array([run.metric(name, joint=i) for i in range(2)])
        np.testing.assert_allclose(peer[name][0], engine, rtol=1e-10, err_msg=name)


def test_jax_peer_notices_another_seed(compiled):
    # The comparison can fail: another noise seed moves the metrics far beyond roundoff.
    config = RunConfig(T=1.5).replace(**{"memory.kind": "full", **OF_NOISE})
    run = aofstsm.simulate(config)
    peer = simulate_jax(config.replace(seed=1))
    engine = np.array([run.metric("control_effort", joint=i) for i in range(2)])
    assert np.max(np.abs(peer["control_effort"][0] - engine) / engine) > 1e-6
