"""The R-theta-Z robot of the sliding-mode repetitive learning paper (eq. 37-39): structure, energy, kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _testing as testing
from flexctl.papers.plants import RThetaZRobot

FRICTIONLESS = dict(b_theta=0.0, b_R=0.0, b_Z=0.0, F_theta=0.0, F_R=0.0, F_Z=0.0)


def random_states(gen, n):
    x = np.empty((n, 6))
    x[:, 0] = gen.uniform(-3, 3, n)
    x[:, 1] = gen.uniform(0.1, 0.4, n)
    x[:, 2] = gen.uniform(-0.1, 0.1, n)
    x[:, 3:] = gen.normal(size=(n, 3)) * [1.0, 0.3, 0.3]
    return x


def test_structure_of_eq_37_to_39():
    p = RThetaZRobot()
    mr = p.M3 + p.M4
    q, qd = np.array([0.3, 0.2, 0.05]), np.array([0.7, -0.4, 0.1])
    np.testing.assert_allclose(p.mass_matrix_diagonal(q), [p.I1 + p.I2 + mr * 0.04, mr, p.M4], rtol=1e-15)
    fr = p.friction(qd)
    np.testing.assert_allclose(fr, [p.b_theta * 0.7 + p.F_theta * math.tanh(0.7 / p.coulomb_velocity),
                                    -p.b_R * 0.4 - p.F_R * math.tanh(0.4 / p.coulomb_velocity),
                                    p.b_Z * 0.1 + p.F_Z * math.tanh(0.1 / p.coulomb_velocity)], rtol=1e-14)
    h = p.bias(q, qd)
    np.testing.assert_allclose(h - fr, [2 * mr * 0.2 * (-0.4) * 0.7, -mr * 0.2 * 0.49, p.M4 * p.g], rtol=1e-14)
    # at rest only gravity on Z remains; friction is odd in the velocity
    np.testing.assert_allclose(p.bias(q, np.zeros(3)), [0.0, 0.0, p.M4 * p.g], atol=1e-15)
    np.testing.assert_allclose(p.friction(-qd), -fr, rtol=1e-15)


def test_energy_is_conserved_without_friction_or_input():
    p = RThetaZRobot(**FRICTIONLESS)
    x = np.array([0.0, 0.25, 0.0, 1.5, 0.2, 0.1])
    u = np.array([0.0, 0.0, p.M4 * p.g])  # gravity held by the Z force: then T alone is conserved
    e0 = p.energy(x) - p.M4 * p.g * x[2]
    for _ in range(2000):  # the slider flies outwards (centripetal term) from 0.25 m to about 0.8 m
        x = p.step(x, u)
    assert x[1] > 0.5
    assert p.energy(x) - p.M4 * p.g * x[2] == pytest.approx(e0, rel=1e-8)
    # and with gravity acting (no input at all), T + M4 g Z is
    x = np.array([0.0, 0.25, 0.0, 1.0, 0.0, 0.5])
    e0 = p.energy(x)
    for _ in range(500):
        x = p.step(x, np.zeros(3))
    assert p.energy(x) == pytest.approx(e0, rel=1e-10)


def test_friction_only_dissipates():
    p = RThetaZRobot()
    x = np.array([0.0, 0.3, 0.0, 2.0, -0.3, 0.4])
    u = np.array([0.0, 0.0, p.M4 * p.g])
    e = [p.energy(x) - p.M4 * p.g * x[2]]
    for _ in range(2000):
        x = p.step(x, u)
        e.append(p.energy(x) - p.M4 * p.g * x[2])
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < 0.05 * e[0]


def test_power_balance_with_an_input():
    # d/dt (T + M4 g Z) = u . q'  without friction (passivity of eq. 37-39 with the Christoffel terms)
    p = RThetaZRobot(**FRICTIONLESS)
    x = np.array([0.0, 0.25, 0.0, 0.5, 0.0, 0.0])
    u = np.array([0.2, -0.5, 30.0])
    e0 = p.energy(x)
    work = 0.0
    for _ in range(1000):
        x1 = p.step(x, u)
        work += 0.5 * p.dt * float(u @ (x[3:] + x1[3:]))
        x = x1
    assert p.energy(x) - e0 == pytest.approx(work, rel=1e-5)


def test_inverse_dynamics_inverts_the_forward_model():
    p = RThetaZRobot()
    gen = testing.rng(7)
    x = random_states(gen, 50)
    qdd = gen.normal(size=(50, 3))
    u = p.inverse_dynamics(x[:, :3], x[:, 3:], qdd)
    np.testing.assert_allclose(p.derivative(x, u)[:, 3:], qdd, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(p.derivative(x, u)[:, :3], x[:, 3:])


def test_inverse_dynamics_torque_tracks_a_reference_open_loop():
    p = RThetaZRobot()
    t = np.arange(2001) * p.dt
    q = np.stack([0.5 * np.sin(t), 0.25 + 0.05 * np.sin(2 * t), 0.02 * np.cos(t)], axis=1)
    qd = np.stack([0.5 * np.cos(t), 0.1 * np.cos(2 * t), -0.02 * np.sin(t)], axis=1)
    qdd = np.stack([-0.5 * np.sin(t), -0.2 * np.sin(2 * t), -0.02 * np.cos(t)], axis=1)
    # the mid-step input of each interval (ZOH): the RK4 run follows q_d to O(dt^2) over 2 s
    tm = t[:-1] + 0.5 * p.dt
    qm = np.stack([0.5 * np.sin(tm), 0.25 + 0.05 * np.sin(2 * tm), 0.02 * np.cos(tm)], axis=1)
    qdm = np.stack([0.5 * np.cos(tm), 0.1 * np.cos(2 * tm), -0.02 * np.sin(tm)], axis=1)
    qddm = np.stack([-0.5 * np.sin(tm), -0.2 * np.sin(2 * tm), -0.02 * np.cos(tm)], axis=1)
    u = p.inverse_dynamics(qm, qdm, qddm)
    xs = p.simulate(np.concatenate([q[0], qd[0]]), u)
    assert np.max(np.abs(xs[:, :3] - q)) < 2e-4


def test_batch_step_equals_the_float_path():
    p = RThetaZRobot()
    gen = testing.rng(8)
    x = random_states(gen, 6)
    u = gen.normal(size=(6, 3)) * [1.0, 10.0, 30.0]
    batch = p.step(x, u)
    for r in range(6):
        np.testing.assert_array_equal(batch[r], p.step_floats(x[r].tolist(), u[r].tolist()))


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-0.5, 0.5), y=st.floats(-0.5, 0.5), z=st.floats(-0.3, 0.3))
def test_inverse_kinematics_round_trip(x, y, z):
    if math.hypot(x, y) < 1e-3:
        return
    q = RThetaZRobot.inverse_kinematics(np.array([x, y, z]))
    np.testing.assert_allclose(RThetaZRobot.forward_kinematics(q), [x, y, z], atol=1e-15)
    assert q[1] == pytest.approx(math.hypot(x, y)) and -math.pi <= q[0] <= math.pi


def test_inverse_kinematics_rates_match_finite_differences():
    h = 1e-4
    t = np.arange(-2, 3) * h + 0.7
    # a path that crosses theta = pi (the unwrap) with non-trivial R and Z motion
    p = np.stack([-0.2 + 0.05 * np.cos(3 * t), 0.1 * np.sin(2 * t), 0.03 * t ** 2], axis=1)
    pd = np.stack([-0.15 * np.sin(3 * t), 0.2 * np.cos(2 * t), 0.06 * t], axis=1)
    pdd = np.stack([-0.45 * np.cos(3 * t), -0.4 * np.sin(2 * t), 0.06 * np.ones_like(t)], axis=1)
    q, qd, qdd = RThetaZRobot.inverse_kinematics(p, pd, pdd)
    np.testing.assert_allclose((q[3] - q[1]) / (2 * h), qd[2], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose((qd[3] - qd[1]) / (2 * h), qdd[2], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose((q[3] - 2 * q[2] + q[1]) / h ** 2, qdd[2], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(RThetaZRobot.forward_kinematics(q), p, atol=1e-15)


def test_inverse_kinematics_rejects_the_axis():
    with pytest.raises(ValueError, match="^p:"):
        RThetaZRobot.inverse_kinematics(np.array([0.0, 0.0, 0.1]))


@pytest.mark.parametrize("name, over", [
    ("M4", dict(M4=-1.0)),
    ("M3", dict(M3=0.0)),
    ("I1", dict(I1=math.nan)),
    ("I1", dict(I1=0.0, I2=0.0)),
    ("b_Z", dict(b_Z=-0.1)),
    ("F_R", dict(F_R=math.inf)),
    ("coulomb_velocity", dict(coulomb_velocity=0.0)),
    ("dt", dict(dt=-1e-3)),
    ("g", dict(g=math.nan)),
    ("M3", dict(M3=1e308, M4=1e308)),  # M3 + M4 overflows
    ("g", dict(g=1e308)),  # M4 g overflows, g the extreme one
    ("M4", dict(M4=1e307, g=100.0)),
    ("F_Z", dict(F_Z=1e300, coulomb_velocity=1e-10)),  # friction slope / inertia overflows
    ("I1", dict(I2=1e308, I1=1e308)),  # I1 + I2 overflows: the first is named
])
def test_bad_parameters_name_themselves(name, over):
    with pytest.raises(ValueError, match=f"^{name}:"):
        RThetaZRobot(**over)


def test_parameters_are_fixed_after_construction():
    p = RThetaZRobot()
    with pytest.raises(AttributeError, match="^M4:"):
        p.M4 = 10.0
    assert p.M4 == 2.5 and "M4=2.5" in repr(p)
