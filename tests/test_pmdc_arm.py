"""flexctl.papers.plants.PmdcArm: kinematics (Nazin, Alazki & Poznyak 2023, eq. 35), Lagrangian structure, motor law (eq. 25-29)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl.papers.plants import PmdcArm
from flexctl.papers.plants.pmdc_arm import J_PAPER, K_A_PAPER, K_E_PAPER, L_A_PAPER, W_PAPER

ARM = PmdcArm()
angles = st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3).map(np.array)
rates = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array)


def eq35(q, l1=0.35, l2=0.67):
    """Eq. 35 as printed: x = l1 cos(phi2) cos(phi1) + l2 cos(phi2 + phi3) cos(phi1), etc."""
    p1, p2, p3 = q
    return np.array([l1 * math.cos(p2) * math.cos(p1) + l2 * math.cos(p2 + p3) * math.cos(p1),
                     l1 * math.cos(p2) * math.sin(p1) + l2 * math.cos(p2 + p3) * math.sin(p1),
                     l1 * math.sin(p2) + l2 * math.sin(p2 + p3)])


def kinetic_energy_by_hand(q, qd, arm=ARM):
    """1/2 m1 |v_elbow|^2 + 1/2 m2 |v_tip|^2 + 1/2 (W q')' J (W q'), velocities by central differences of the positions."""
    h = 1e-6

    def points(qq):
        p1, p2, _ = qq
        elbow = arm.l1 * np.array([math.cos(p2) * math.cos(p1), math.cos(p2) * math.sin(p1), math.sin(p2)])
        return elbow, eq35(qq, arm.l1, arm.l2)

    (ea, ta), (eb, tb) = points(q + h * qd), points(q - h * qd)
    ve, vt = (ea - eb) / (2 * h), (ta - tb) / (2 * h)
    wq = arm.W @ qd
    return 0.5 * arm.m1 * ve @ ve + 0.5 * arm.m2 * vt @ vt + 0.5 * wq @ arm.J @ wq


# -- kinematics -------------------------------------------------------------------------------------------------------
def test_forward_kinematics_special_poses():
    np.testing.assert_allclose(ARM.forward_kinematics([0.0, 0.0, 0.0]), [1.02, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(ARM.forward_kinematics([math.pi / 2, 0.0, math.pi / 2]), [0.0, 0.35, 0.67], atol=1e-15)
    np.testing.assert_allclose(ARM.forward_kinematics([0.3, math.pi / 2, 0.0]), [0.0, 0.0, 1.02], atol=1e-15)
    np.testing.assert_allclose(ARM.forward_kinematics([math.pi, 0.0, math.pi]), [0.32, 0.0, 0.0], atol=1e-15)


@settings(max_examples=50)
@given(q=angles)
def test_forward_kinematics_is_eq_35(q):
    np.testing.assert_allclose(ARM.forward_kinematics(q), eq35(q), rtol=1e-14, atol=1e-15)


@settings(max_examples=50)
@given(q=angles, qd=rates, qdd=rates)
def test_jacobian_and_bias_by_differences(q, qd, qdd):
    h = 1e-6
    jac = ARM.jacobian(q)
    num = np.array([(eq35(q + h * e) - eq35(q - h * e)) / (2 * h) for e in np.eye(3)]).T
    np.testing.assert_allclose(jac, num, atol=1e-8)
    # p'' along q(t) = q + qd t + qdd t^2/2 at t = 0 equals J qdd + J' qd
    hh = 1e-4
    path = lambda t: eq35(q + qd * t + 0.5 * qdd * t * t)  # noqa: E731
    acc = (path(hh) - 2 * path(0.0) + path(-hh)) / hh**2
    np.testing.assert_allclose(jac @ qdd + ARM.jacobian_bias(q, qd), acc, atol=1e-5)
    p, pd = ARM.tip(np.concatenate((q, qd, np.zeros(3))))
    np.testing.assert_allclose(pd, jac @ qd, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_inverse_kinematics_round_trip(elbow):
    gen = np.random.default_rng(3)
    for _ in range(50):
        d = gen.uniform(0.33, 1.01)
        direction = gen.normal(size=3)
        direction[:2] += 0.1 * np.sign(direction[:2])  # off the base axis
        p = d * direction / np.linalg.norm(direction)
        q = ARM.inverse_kinematics(p, elbow)
        np.testing.assert_allclose(ARM.forward_kinematics(q), p, atol=1e-12)
        assert (q[2] < 0) == (elbow == "up")
    with pytest.raises(ValueError, match=r"^p:"):
        ARM.inverse_kinematics([0.35, 2.35, 0.8])  # the paper's ellipse centre: 2.5 m away, out of reach
    with pytest.raises(ValueError, match=r"^p:"):
        ARM.inverse_kinematics([0.0, 0.0, 0.5])
    with pytest.raises(ValueError, match=r"^elbow:"):
        ARM.inverse_kinematics([0.5, 0.0, 0.5], "sideways")


# -- Lagrangian structure ---------------------------------------------------------------------------------------------
@settings(max_examples=50)
@given(q=angles, qd=rates)
def test_inertia_symmetric_positive_definite_and_the_kinetic_energy(q, qd):
    d = ARM.inertia(q)
    np.testing.assert_array_equal(d, d.T)
    assert np.linalg.eigvalsh(d)[0] > 0.0
    # D is the Hessian of the kinetic energy in q': 1/2 q' D q' equals the energy of the two masses and the rotors
    np.testing.assert_allclose(0.5 * qd @ d @ qd, kinetic_energy_by_hand(q, qd), rtol=1e-7, atol=1e-12)


def test_inertia_includes_the_rotors_when_the_links_give_none():
    # arm straight up: the base rotation sees no link inertia, only W' J W (positive definite)
    d = ARM.inertia([0.0, math.pi / 2, 0.0])
    assert d[0, 0] == pytest.approx(ARM.rotor_inertia[0, 0], rel=1e-9)
    np.testing.assert_allclose(ARM.rotor_inertia, ARM.W.T @ ARM.J @ ARM.W, rtol=1e-15)


@settings(max_examples=50)
@given(q=angles, qd=rates, x=rates)
def test_d_dot_minus_2c_is_skew_symmetric(q, qd, x):
    h = 1e-6
    d_dot = (ARM.inertia(q + h * qd) - ARM.inertia(q - h * qd)) / (2 * h)
    c = ARM.coriolis_matrix(q, qd)
    n = d_dot - 2.0 * c
    assert abs(x @ n @ x) <= 1e-6 * (1.0 + x @ x) * (1.0 + qd @ qd)
    np.testing.assert_allclose(c @ qd, ARM.coriolis(q, qd), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ARM.inertia_partials(q)[1], (ARM.inertia(q + [0, h, 0]) - ARM.inertia(q - [0, h, 0])) / (2 * h),
                               atol=1e-8)


@settings(max_examples=50)
@given(q=angles, qd=rates, cur=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).map(np.array),
       dist=st.lists(st.floats(-0.8, 0.8), min_size=3, max_size=3).map(np.array))
def test_the_inlined_loop_is_eq_25_term_by_term(q, qd, cur, dist):
    """derivatives() and task_space_torque() (one shared closure, for speed) against inertia(), coriolis(),
    gravity() and air_resistance(), which are written out separately."""
    arm = PmdcArm(k_res=0.05)
    x = np.concatenate((q, qd, cur))
    va = np.array([3.0, -2.0, 1.0])
    rest = arm.torque(x) + dist - arm.coriolis(q, qd) - arm.gravity(q) - arm.air_resistance(qd)
    dx = arm.derivatives(x, va, dist)
    scale = 1.0 + np.max(np.abs(rest))
    np.testing.assert_allclose(arm.inertia(q) @ dx[3:6], rest, rtol=1e-10, atol=1e-11 * scale)
    np.testing.assert_allclose(arm.L_a * dx[6:9], va - arm.R_a * cur - arm.K_e * (arm.W @ qd), rtol=1e-12, atol=1e-12)
    try:
        jac = arm.jacobian(q)
        qdd = np.linalg.solve(jac, np.array([0.5, -0.7, 0.2]) - arm.jacobian_bias(q, qd))
        tau = arm.task_space_torque(x, [0.5, -0.7, 0.2])
    except (np.linalg.LinAlgError, ValueError):
        return  # a kinematic singularity
    if np.linalg.cond(jac) > 1e6:
        return
    want = arm.inertia(q) @ qdd + arm.coriolis(q, qd) + arm.gravity(q)
    np.testing.assert_allclose(tau, want, rtol=1e-7, atol=1e-7 * (1.0 + np.max(np.abs(want))))


@settings(max_examples=40)
@given(q=angles, qd=rates, cur=st.lists(st.floats(-50.0, 50.0), min_size=3, max_size=3).map(np.array),
       dist=st.lists(st.floats(-0.8, 0.8), min_size=3, max_size=3).map(np.array))
def test_energy_balance_of_the_equations_of_motion(q, qd, cur, dist):
    """d/dt (1/2 q' D q' + V) = q'.(tau + disturbance - air) along derivatives(): the power balance."""
    arm = PmdcArm(k_res=0.05)  # a drag large enough to be seen
    x = np.concatenate((q, qd, cur))
    dx = arm.derivatives(x, np.zeros(3), dist)
    h = 1e-6
    e_dot = (arm.energy(x + h * dx) - arm.energy(x - h * dx)) / (2 * h)
    power = qd @ (arm.torque(x) + dist - arm.air_resistance(qd))
    assert e_dot == pytest.approx(power, rel=1e-6, abs=1e-6)
    assert qd @ arm.air_resistance(qd) >= 0.0  # the air resistance of eq. 36 only dissipates


def test_energy_is_conserved_without_torque_by_simulation():
    """No current, no drag, no disturbance: RK4 conserves 1/2 q' D q' + V to its truncation error. (A huge
    inductance keeps the current at zero: the arm swings freely under gravity.)"""
    arm = PmdcArm(k_res=0.0, L_a=[1e12] * 3)
    x = np.array([0.2, 0.4, -0.9, 1.0, -0.5, 0.8, 0.0, 0.0, 0.0])
    e0 = arm.energy(x)
    scale = 0.5 * x[3:6] @ arm.inertia(x[:3]) @ x[3:6] + arm.g * (arm.m1 + arm.m2) * (arm.l1 + arm.l2)
    swing = []
    for _ in range(2000):
        x = arm.step(x, np.zeros(3), 1e-3)
        swing.append(arm.potential(x[:3]))
    assert abs(arm.energy(x) - e0) <= 1e-7 * scale
    assert np.ptp(swing) > 0.1 * scale  # it did move: energy went back and forth between the two forms
    assert np.max(np.abs(arm.torque(x))) < 1e-9


# -- motors: eq. 25 (third line) and the voltage law of eq. 27-29 -----------------------------------------------------
def test_armature_equation():
    gen = np.random.default_rng(4)
    x = gen.normal(size=9)
    va = gen.normal(size=3) * 10
    dx = ARM.derivatives(x, va)
    np.testing.assert_allclose(ARM.L_a * dx[6:9] + ARM.R_a * x[6:9] + ARM.K_e * (ARM.W @ x[3:6]), va, rtol=1e-12)
    np.testing.assert_allclose(ARM.torque(x), ARM.W @ ARM.K_a @ x[6:9], rtol=1e-12)
    np.testing.assert_array_equal(dx[:3], x[3:6])


def test_voltage_law_cancels_resistance_and_back_emf():
    """With v = R I + K_e W q' + v2 (eq. 27-28), L I' = v2 (eq. 29); the held v2 = R (I_ref - I)/(1 - exp(-R dt/L))
    brings the current, hence the torque, to the command by the end of the step."""
    arm = PmdcArm()
    q = arm.inverse_kinematics([0.3, 0.3, 0.45])
    x = np.concatenate((q, [0.5, -0.3, 0.2], arm.holding_current(q)))
    tau = arm.gravity(q) + np.array([0.3, -0.2, 0.1])
    dt = 1e-3
    va = arm.voltage(x, tau, dt)
    i_ref = np.linalg.solve(arm.W @ arm.K_a, tau)
    v2 = va - arm.R_a * x[6:9] - arm.K_e * (arm.W @ x[3:6])
    np.testing.assert_allclose(arm.L_a * arm.derivatives(x, va)[6:9], v2, rtol=1e-12, atol=1e-12)
    a = arm.R_a * dt / arm.L_a
    np.testing.assert_allclose(v2, arm.R_a * (i_ref - x[6:9]) / (1.0 - np.exp(-a)), rtol=1e-12)
    x1 = arm.step(x, va, dt)
    # within the step only the back-EMF drifts (with q'): the residual is second order in dt
    assert np.max(np.abs(arm.torque(x1) - tau)) < 1e-3 * np.max(np.abs(tau))
    np.testing.assert_allclose(arm.torque(np.concatenate((q, np.zeros(3), arm.holding_current(q)))), arm.gravity(q),
                               rtol=1e-9, atol=1e-9)
    # without back-EMF the held voltage lands on I_ref exactly (integrated finely: the exponential, not RK4's error)
    quiet = PmdcArm(K_e=[1e-15] * 3, substeps=50)
    x1 = quiet.step(x, quiet.voltage(x, tau, dt), dt)
    np.testing.assert_allclose(x1[6:9], i_ref, rtol=1e-9)
    # a slow armature (R dt / L -> 0): the law tends to eq. 29 integrated over the step, L (I_ref - I) / dt
    slow = PmdcArm(L_a=[1e9] * 3)
    v2 = slow.voltage(x, tau, dt) - slow.R_a * x[6:9] - slow.K_e * (slow.W @ x[3:6])
    np.testing.assert_allclose(v2, slow.L_a * (i_ref - x[6:9]) / dt, rtol=1e-9)


def test_the_reading_of_sec_6_5_is_a_drive_and_the_literal_one_is_not():
    """The chosen units and layout (module docstring) against the literal SI reading of the printed matrices:
    holding the arm still at the demo's start pose."""
    from flexctl.papers.demos import mirror_descent_arm as demo

    arm, literal = PmdcArm(), PmdcArm.as_printed()
    q = demo.initial_state(arm)[:3]
    hold = arm.holding_current(q)
    assert np.all(np.abs(hold) < 5.0) and np.max(np.abs(hold)) > 1.0  # amperes
    assert np.max(np.abs(literal.holding_current(q))) > 1e4  # W K_a of the printed matrices: condition ~2e3
    assert np.linalg.cond(literal.W @ literal.K_a) > 1e3 > np.linalg.cond(arm.W @ arm.K_a)
    # one geared motor per joint: diagonal W, K_a and J with the printed diagonals (W with its exponent)
    np.testing.assert_array_equal(arm.W, 1e3 * np.diag(np.diag(W_PAPER)))
    np.testing.assert_array_equal(arm.K_a, np.diag(np.diag(K_A_PAPER)))
    np.testing.assert_allclose(arm.J, 1e-4 * np.diag(np.diag(J_PAPER)), rtol=1e-15)  # kg cm^2
    np.testing.assert_allclose(arm.K_e, 1e-3 * np.array(K_E_PAPER), rtol=1e-15)  # mV s/rad
    np.testing.assert_allclose(arm.L_a, 1e-3 * np.array(L_A_PAPER), rtol=1e-15)  # mH
    # a PMDC motor's torque and back-EMF constants agree in SI units: here within a factor 4, literally 1e3 apart
    ratio = arm.K_e / np.diag(arm.K_a)
    assert np.all((1.0 <= ratio) & (ratio < 4.0))
    assert np.min(literal.K_e / np.abs(np.diag(literal.K_a))) > 1e3
    # the rotors through the gears: a few per cent of the links' inertia at the start pose
    d = arm.inertia(q)
    assert np.all(np.diag(arm.rotor_inertia) < 0.05 * np.diag(d))


def test_task_space_torque_gives_the_commanded_tip_acceleration():
    arm = PmdcArm(k_res=0.0)
    q = arm.inverse_kinematics([0.4, -0.2, 0.5])
    qd = np.array([0.3, -0.4, 0.5])
    u = np.array([0.7, -1.1, 0.4])
    x = np.concatenate((q, qd, np.zeros(3)))
    tau = arm.task_space_torque(x, u)
    x[6:9] = np.linalg.solve(arm.W @ arm.K_a, tau)  # the current that makes it
    qdd = arm.derivatives(x, np.zeros(3))[3:6]
    np.testing.assert_allclose(arm.jacobian(q) @ qdd + arm.jacobian_bias(q, qd), u, rtol=1e-7, atol=1e-9)


def test_disturbance_uniform_seeded():
    a, b = PmdcArm(seed=7), PmdcArm(seed=7)
    many = a.disturbance(20000)
    assert many.shape == (20000, 3)
    assert np.all(np.abs(many) <= 0.8) and np.max(np.abs(many)) > 0.79
    assert abs(np.mean(many)) < 0.02 and np.var(many) == pytest.approx(0.8**2 / 3, rel=0.03)
    np.testing.assert_array_equal(np.array([b.disturbance() for _ in range(5)]), many[:5])
    assert not np.array_equal(PmdcArm(seed=8).disturbance(), many[0])


# -- parameters -------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name,kw", [
    ("l1", dict(l1=-0.35)), ("l2", dict(l2=0.0)), ("m1", dict(m1=math.nan)), ("m2", dict(m2=math.inf)),
    ("k_res", dict(k_res=-1.0)), ("disturbance_bound", dict(disturbance_bound=-0.1)),
    ("W", dict(W=np.eye(2))), ("W", dict(W=np.full((3, 3), math.nan))),
    ("K_a", dict(K_a=np.ones((3, 3)))),  # W K_a singular
    ("J", dict(J=-np.eye(3))), ("J", dict(J=[[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),
    ("L_a", dict(L_a=[2.0, 0.0, 2.0])), ("K_e", dict(K_e=np.ones((3, 3)))), ("R_a", dict(R_a=[1.0, 1.0])),
    ("substeps", dict(substeps=0)),
    ("l1", dict(l1=1e200)),  # l1^2 m1 overflows: the result is not finite
    ("m2", dict(m2=1e307, l2=100.0)),
    ("W", dict(W=np.array(W_PAPER) * 1e200)),  # W' J W and W K_a overflow
    ("J", dict(J=np.array(J_PAPER) * 1e306, W=np.array(W_PAPER) * 1e3)),
])
def test_bad_parameters_name_themselves(name, kw):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        PmdcArm(**kw)


def test_step_rejects_non_finite_results():
    with pytest.raises(ValueError, match=r"^v_a:"):
        ARM.step(np.zeros(9), [math.nan, 0.0, 0.0], 1e-3)
    with pytest.raises(ValueError, match=r"^dt:"):
        ARM.step(np.zeros(9), [1e300, 0.0, 0.0], 1e-3)
    with pytest.raises(ValueError, match=r"^dt:"):
        ARM.step(np.zeros(9), np.zeros(3), -1e-3)
