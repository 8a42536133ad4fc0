"""The payload (docs/model.md §14): a point mass at the tip of the last link, picked up mid-run.

M(q) with the payload is checked against the closed form of a point mass, M + m_p J_tipᵀ J_tip
(J_tip the tip's translational Jacobian, written here for a planar arm), and the paper's arm
with the payload against its serial model with the same payload.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import aofstsm
from aofstsm import ConfigError, RunConfig
from aofstsm.cli import CONF_DIR
from aofstsm.config.tree import load_arm
from aofstsm.plants import serial, two_link

PLANTS = Path(CONF_DIR) / "plant"


def tip_jacobian_planar(a, q):
    """∂(x, y)_tip / ∂q of a planar arm of link lengths ``a`` (every joint about z)."""
    phi = np.cumsum(q)
    J = np.zeros((2, len(q)))
    for j in range(len(q)):
        J[0, j] = -np.sum(a[j:] * np.sin(phi[j:]))
        J[1, j] = np.sum(a[j:] * np.cos(phi[j:]))
    return J


def serial_mass(row, q):
    n = len(q)
    M = np.empty((n, n))
    serial.mass_matrix(row, np.asarray(q, float), M, np.empty(serial.work_length(n)))
    return M


@pytest.mark.parametrize("m_p", [0.25, 2.0])
def test_serial_payload_mass_matrix_is_the_point_mass_closed_form(m_p):
    arm = load_arm(PLANTS / "planar3.yaml")  # uniform rods: the last link's COM is mid-link
    row = serial.pack(RunConfig(plant=arm))
    loaded = serial.with_payload(row, m_p)
    a = np.array([link.a for link in arm.links])
    rng = np.random.default_rng(3)
    for q in rng.uniform(-np.pi, np.pi, size=(5, 3)):
        J = tip_jacobian_planar(a, q)
        expected = serial_mass(row, q) + m_p * J.T @ J
        np.testing.assert_allclose(serial_mass(loaded, q), expected, rtol=1e-12, atol=1e-12)


def test_two_link_payload_equals_its_serial_model_with_the_same_payload():
    m_p = 0.7
    closed = two_link.with_payload(two_link.pack(RunConfig()), m_p)
    dh = load_arm(PLANTS / "two_link_dh.yaml")
    chain = serial.with_payload(serial.pack(RunConfig(plant=dh)), m_p)
    assert closed[two_link.M2] == pytest.approx(0.1 + m_p)
    rng = np.random.default_rng(5)
    for q, qdot in zip(rng.uniform(-3, 3, (5, 2)), rng.uniform(-2, 2, (5, 2)), strict=True):
        Mc, bc = np.empty((2, 2)), np.empty(2)
        Ms, bs = np.empty((2, 2)), np.empty(2)
        two_link.terms(closed, q, qdot, Mc, bc, np.empty(2))
        serial.plant_terms(chain, q, qdot, Ms, bs, np.empty(serial.work_length(2)))
        np.testing.assert_allclose(Ms, Mc, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(bs, bc, rtol=1e-12, atol=1e-12)


def test_serial_payload_moves_the_com_and_keeps_the_link_mass_sum():
    arm = load_arm(PLANTS / "planar3.yaml")
    row = serial.pack(RunConfig(plant=arm))
    loaded = serial.with_payload(row, 1.0)
    b = serial.HEADER + serial.JOINT_BLOCK * 2
    assert loaded[b + serial.J_M] == pytest.approx(2.0)  # 1 kg rod + 1 kg payload
    # COM halfway between the rod's (−0.15, 0, 0) and the tip (0, 0, 0).
    np.testing.assert_allclose(loaded[b + serial.J_RX : b + serial.J_RZ + 1], [-0.075, 0, 0])
    # Izz about the new COM: the rod's m l²/12 + 1 · 0.075² + 1 · 0.075².
    assert loaded[b + serial.J_IZZ] == pytest.approx(0.0075 + 2 * 0.075**2)
    np.testing.assert_array_equal(loaded[:b], row[:b])  # the other links are untouched


def _payload(config, **changes):
    return config.replace(plant=dataclasses.replace(config.plant, **changes))


def test_before_the_pickup_the_run_is_the_run_without_payload_bit_for_bit():
    base = RunConfig(T=1.0)
    t_p = 0.4
    without = aofstsm.simulate(base)
    picked = aofstsm.simulate(_payload(base, payload_mass=0.5, payload_time=t_p))
    assert picked.status == "ok"
    t = np.arange(base.n_steps) * base.dt
    # q_k for t_k <= t_p comes from steps that all started before the pickup.
    before = t <= t_p
    after = t > t_p + 0.05
    for name in ("q", "qdot", "tau"):
        np.testing.assert_array_equal(picked.signal(name)[before], without.signal(name)[before])
    assert np.abs(picked.signal("q")[after] - without.signal("q")[after]).max() > 1e-6


def test_pickup_at_zero_is_the_arm_with_the_heavier_link_bit_for_bit():
    base = RunConfig(T=0.5)
    picked = aofstsm.simulate(_payload(base, payload_mass=0.3, payload_time=0.0))
    heavier = aofstsm.simulate(_payload(base, m2=0.1 + 0.3))
    np.testing.assert_array_equal(picked.timeseries, heavier.timeseries)
    np.testing.assert_array_equal(picked.metrics, heavier.metrics)


@pytest.mark.parametrize(
    ("field", "value", "text"),
    [
        ("plant.payload_mass", -0.1, ">= 0.0"),
        ("plant.payload_time", -0.5, "0.0 <= value <= 10.0"),
        ("plant.payload_time", 11.0, "0.0 <= value <= 10.0"),
    ],
)
def test_bad_payload_is_refused_in_one_line(field, value, text):
    with pytest.raises(ConfigError) as err:
        aofstsm.validate(RunConfig().replace(**{field: value}))
    message = str(err.value)
    assert field in message and repr(value) in message and text in message
    assert "\n" not in message
