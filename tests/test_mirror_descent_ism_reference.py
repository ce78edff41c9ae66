"""flexctl.reference.MirrorDescentIsm against closed forms of the law (Nazin, Alazki & Poznyak 2023, eq. 14-24).

The step-by-step numbers were worked out by hand from the equations, not by running either implementation.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _testing as testing
from flexctl._contract import ConfigError
from flexctl.reference import MirrorDescentIsm
from flexctl.reference.mirror_descent_ism import hessian_times, project

GOOD = dict(dt=0.01, radius=1.0, theta=0.5, c0=1.0, c1=0.5, c2=0.25, rho=0.1)
ZERO = (0.0, 0.0, 0.0)

vec3 = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).map(np.array)


def make(**kw) -> MirrorDescentIsm:
    return MirrorDescentIsm(**dict(GOOD, **kw))


# -- the mirror map of the ball: P = grad U*, H = Hess U* (eq. 20, 23) ----------------------------------------------
def conjugate(w, r):
    """U*(w) = max_{||z|| <= r} (w.z - |z|^2/2), by hand: |w|^2/2 inside, r|w| - r^2/2 outside."""
    nw = float(np.linalg.norm(w))
    return 0.5 * nw * nw if nw <= r else r * nw - 0.5 * r * r


@settings(max_examples=60)
@given(w=vec3, r=st.floats(0.05, 5.0))
def test_projection_is_the_gradient_of_the_conjugate(w, r):
    p = project(w, r)
    nw = np.linalg.norm(w)
    assert np.linalg.norm(p) <= r * (1 + 1e-12)
    if nw <= r:
        np.testing.assert_array_equal(p, w)
    else:
        np.testing.assert_allclose(p, r * w / nw, rtol=1e-14)
        if abs(nw - r) > 1e-3:  # central differences of U* away from the kink of its Hessian
            h = 1e-6
            g = [(conjugate(w + h * e, r) - conjugate(w - h * e, r)) / (2 * h) for e in np.eye(3)]
            np.testing.assert_allclose(g, p, atol=1e-7)


@settings(max_examples=60)
@given(w=vec3, a=vec3, r=st.floats(0.05, 5.0))
def test_hessian_is_the_jacobian_of_the_projection(w, a, r):
    ha = hessian_times(w, a, r)
    nw = np.linalg.norm(w)
    if nw <= r:
        np.testing.assert_array_equal(ha, a)
        return
    # closed form: the tangential part of a, scaled by r/|w|; the radial part is annihilated
    closed = (r / nw) * (a - w * (w @ a) / (w @ w))
    np.testing.assert_allclose(ha, closed, rtol=1e-12, atol=1e-12 * np.linalg.norm(a))
    assert abs(hessian_times(w, w, r) @ w) <= 1e-12 * (w @ w)
    if nw > 1.001 * r:
        h = 1e-6 * max(nw, 1.0)
        jac = np.array([(project(w + h * e, r) - project(w - h * e, r)) / (2 * h) for e in np.eye(3)]).T
        np.testing.assert_allclose(jac @ a, ha, atol=1e-6 * (1.0 + np.linalg.norm(a)))


def test_projection_and_hessian_by_hand():
    # w = (3, 4, 0), r = 1: P = (0.6, 0.8, 0); a = (1, 0, 0): w.a = 3, |w|^2 = 25,
    # a - w (3/25) = (1 - 0.36, -0.48, 0) = (0.64, -0.48, 0), times r/|w| = 0.2 -> (0.128, -0.096, 0)
    np.testing.assert_allclose(project([3.0, 4.0, 0.0], 1.0), [0.6, 0.8, 0.0], rtol=1e-15)
    np.testing.assert_allclose(hessian_times([3.0, 4.0, 0.0], [1.0, 0.0, 0.0], 1.0), [0.128, -0.096, 0.0],
                               rtol=1e-14, atol=1e-17)
    # on the sphere itself the inside formulas hold (eq. 20 and 23 are continuous there)
    np.testing.assert_array_equal(project([0.6, 0.8, 0.0], 1.0), [0.6, 0.8, 0.0])
    np.testing.assert_array_equal(hessian_times([0.6, 0.8, 0.0], [1.0, 2.0, 3.0], 1.0), [1.0, 2.0, 3.0])


# -- the law, step by step -------------------------------------------------------------------------------------------
def test_first_two_steps_by_hand():
    c = make()
    assert (c.k, c.t, c.initial_status) == (0, 0.0, "Ok")
    # d1 = (0.1, -0.1, 0), d2 = (-0.2, 0.2, 0): eta = 0.5 d2 + d1 = 0, w = 0, P = 0, a = (1, -1, 0), H a = a
    # s = 0.5 d2 + d1 - 0 = 0 -> Sign = 0; u = -2 d2 / 0.5 + x2r' - a / 0.5 = (0.8 - 2, -0.8 + 2, 0 + 1)
    u = c.step([0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.2, 0.1, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(u, [-1.2, 1.2, 1.0], rtol=1e-14)
    np.testing.assert_allclose(c.eta, ZERO, atol=1e-16)
    np.testing.assert_allclose(c.s, ZERO, atol=1e-16)
    np.testing.assert_allclose(c.zeta, [0.01, -0.01, 0.0], rtol=1e-15)  # zeta += dt a after u
    assert (c.k, c.initial_status, c.loss) == (1, "Ok", "l1")
    # t = 0.01, t + theta = 0.51; d1 = (0.05, 0, 0) -> a = (1, 0, 0); w = -zeta = (-0.01, 0.01, 0) inside: P = w
    # d2 = (0.1, 0, 0): s = 0.51 d2 + d1 - w = (0.111, -0.01, 0), Sign = (1, -1, 0)
    # k_t = 1 + 0.5 |x1| + 0.25 |x2| + 0.1 = 1 + 0.15 + 0.025 + 0.1 = 1.275
    # u = -2 d2 / 0.51 - a / 0.51 - k_t Sign = (-1.2 / 0.51 - 1.275, 1.275, 0)
    u = c.step([0.3, 0.0, 0.0], [0.1, 0.0, 0.0], [0.25, 0.0, 0.0], ZERO, ZERO)
    np.testing.assert_allclose(c.s, [0.111, -0.01, 0.0], rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(u, [-1.2 / 0.51 - 1.275, 1.275, 0.0], rtol=1e-14)
    np.testing.assert_allclose(c.zeta, [0.02, -0.01, 0.0], rtol=1e-15)
    assert c.k == 2 and c.t == pytest.approx(0.02, rel=1e-15)


def test_second_step_outside_the_ball():
    # as above with r = 0.005: w = (-0.01, 0.01, 0), |w| = 0.01 sqrt 2 > r
    # P = (r/|w|) w = (-r, r, 0)/sqrt 2; H a with a = (1, 0, 0): w.a = -0.01, |w|^2 = 2e-4, q = -50,
    # a - w q = (0.5, 0.5, 0), times r/|w| = 0.5/sqrt 2 -> (0.25 sqrt 2 ... ) = (0.5, 0.5, 0)/(2 sqrt 2)
    c = make(radius=0.005)
    c.step([0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.2, 0.1, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 1.0])
    u = c.step([0.3, 0.0, 0.0], [0.1, 0.0, 0.0], [0.25, 0.0, 0.0], ZERO, ZERO)
    pw = np.array([-0.005, 0.005, 0.0]) / math.sqrt(2.0)
    ha = np.array([0.5, 0.5, 0.0]) / (2.0 * math.sqrt(2.0))
    s = 0.51 * np.array([0.1, 0.0, 0.0]) + np.array([0.05, 0.0, 0.0]) - pw
    np.testing.assert_allclose(c.s, s, rtol=1e-13)
    want = -2.0 * np.array([0.1, 0.0, 0.0]) / 0.51 - ha / 0.51 - 1.275 * np.sign(s)
    np.testing.assert_allclose(u, want, rtol=1e-13)


@settings(max_examples=80)
@given(d1=vec3, d2=vec3, theta=st.floats(0.01, 2.0), r=st.floats(0.01, 20.0))
def test_s_starts_at_zero_exactly_when_eta_is_admissible(d1, d2, theta, r):
    """Remark 2 / eq. 19: s(0) = eta - P(eta) = 0 iff ||eta|| <= r; otherwise the status says so."""
    c = make(theta=theta, radius=r)
    c.step(d1, d2, ZERO, ZERO, ZERO)
    eta = theta * d2 + d1
    np.testing.assert_array_equal(c.eta, eta)
    if np.linalg.norm(eta) <= r:
        assert c.initial_status == "Ok"
        np.testing.assert_array_equal(c.s, ZERO)
    else:
        assert c.initial_status == "OutOfRange"
        np.testing.assert_allclose(c.s, (1.0 - r / np.linalg.norm(eta)) * eta, rtol=1e-9, atol=1e-12)
        assert np.all(np.isfinite(c.u))  # the controller still runs


def test_initial_status_is_fixed_by_the_first_good_step_and_reset():
    c = make(radius=0.1)
    c.step([np.nan, 0, 0], ZERO, ZERO, ZERO, ZERO)  # a fault: no eta yet
    assert c.initial_status == "Ok" and c.k == 0
    c.step([1.0, 0, 0], ZERO, ZERO, ZERO, ZERO)  # ||eta|| = 1 > 0.1
    assert c.initial_status == "OutOfRange"
    np.testing.assert_array_equal(c.eta, [1.0, 0.0, 0.0])
    c.step(ZERO, ZERO, ZERO, ZERO, ZERO)  # later steps do not touch eta
    np.testing.assert_array_equal(c.eta, [1.0, 0.0, 0.0])
    c.reset()
    assert (c.initial_status, c.k, c.fault_count) == ("Ok", 0, 0)
    np.testing.assert_array_equal(c.zeta, ZERO)
    c.step([0.05, 0, 0], ZERO, ZERO, ZERO, ZERO)
    assert c.initial_status == "Ok"


# -- invariance of s = 0 under a dominated disturbance (eq. 15), in a band of the discretisation size --------------
def closed_loop(dt, t_end=4.0, d1_0=(0.3, -0.2, 0.1), d2_0=(0.0, 0.4, -0.2), f_max=0.9, seed=1, **kw):
    """x1'' = f + u, integrated exactly over each step (u and f held), f random with |f_i| <= f_max, tracking
    x1_ref = (sin t, cos 2t, 0.5 t). Returns t, s, d1 at every step and the controller."""
    cfg = dict(dt=dt, radius=0.6, theta=0.2, c0=1.0, c1=0.0, c2=0.0, rho=0.2)
    cfg.update(kw)
    c = MirrorDescentIsm(**cfg)
    gen = testing.rng(seed)
    n = int(round(t_end / dt))
    ref = lambda t: (np.array([math.sin(t), math.cos(2 * t), 0.5 * t]),  # noqa: E731
                     np.array([math.cos(t), -2 * math.sin(2 * t), 0.5]),
                     np.array([-math.sin(t), -4 * math.cos(2 * t), 0.0]))
    r1, r2, _ = ref(0.0)
    x1, x2 = r1 + np.array(d1_0), r2 + np.array(d2_0)
    ts, ss, d1s = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        t = k * dt
        r1, r2, r2d = ref(t)
        u = c.step(x1, x2, r1, r2, r2d)
        ts[k], ss[k], d1s[k] = t, c.s, x1 - r1
        f = gen.uniform(-f_max, f_max, 3)
        acc = f + u
        x1 = x1 + dt * x2 + 0.5 * dt * dt * acc
        x2 = x2 + dt * acc
    return ts, ss, d1s, c


@pytest.mark.parametrize("dt", [2e-3, 1e-3])
def test_s_stays_in_a_band_of_the_step_size(dt):
    """s' = (t + theta)(f - k Sign(s)): sampled, each component moves by at most (t + theta)(k + f_max) dt per step
    (plus the O(dt^2) drift of the held compensation terms), so from s(0) = 0 it never leaves that band."""
    f_max, k = 0.9, 1.2
    t, s, d1, c = closed_loop(dt, f_max=f_max)
    assert c.initial_status == "Ok" and c.fault_count == 0
    np.testing.assert_array_equal(s[0], ZERO)
    band = (t + 0.2) * (k + f_max) * dt
    ratio = np.max(np.abs(s) / band[:, None])
    assert ratio <= 1.05, ratio
    assert ratio >= 0.2  # the band is the right size, not a loose bound
    # Remark 1: d1 never leaves the admissible ball
    assert np.max(np.linalg.norm(d1, axis=1)) <= 0.6


def test_band_halves_with_the_step():
    _, s1, _, _ = closed_loop(2e-3, t_end=2.0)
    _, s2, _, _ = closed_loop(1e-3, t_end=2.0)
    ratio = np.max(np.abs(s1)) / np.max(np.abs(s2))
    assert 1.5 < ratio < 2.7, ratio


def test_without_the_admissible_eta_there_is_a_reaching_phase():
    """The same loop started with ||eta|| > r: s(0) = eta - P(eta) != 0 and is driven to the band only later."""
    t, s, _, c = closed_loop(1e-3, t_end=2.0, d1_0=(0.9, 0.0, 0.0), d2_0=(0.0, 0.0, 0.0))
    assert c.initial_status == "OutOfRange"
    assert abs(s[0, 0]) == pytest.approx(0.3, rel=1e-12)  # |eta| - r = 0.9 - 0.6
    assert np.max(np.abs(s[-100:])) < 0.1 * abs(s[0, 0])


def test_loss_decreases_under_the_bound_of_theorem_2():
    """F(d1(t)) <= F(P(eta)) + theta/(t + theta)(F(d1(0)) - F(P(eta))) (eq. 24), up to a band of size n (k + f) dt."""
    dt = 1e-3
    t, s, d1, c = closed_loop(dt, t_end=4.0)
    F = np.sum(np.abs(d1), axis=1)
    f_eta = float(np.sum(np.abs(project(c.eta, 0.6))))
    bound = f_eta + 0.2 / (t + 0.2) * (F[0] - f_eta)
    assert np.all(F <= bound + 3 * (1.2 + 0.9) * dt)
    assert F[-1] < 0.1 * F[0]


# -- losses and the boundary layer ------------------------------------------------------------------------------------
def test_loss_subgradients():
    d1 = np.array([0.05, 0.2, -0.3])
    for loss, eps, a in (("l1", 0.0, [1.0, 1.0, -1.0]), ("eps", 0.1, [0.0, 1.0, -1.0]), ("eps", 0.2, [0.0, 0.0, -1.0]),
                         ("eps", 0.0, [1.0, 1.0, -1.0])):
        c = make(loss=loss, eps=eps)
        c.step(d1, ZERO, ZERO, ZERO, ZERO)
        np.testing.assert_array_equal(c.zeta, 0.01 * np.array(a))  # zeta = dt a after the first step
        assert c.loss == loss
    c = make()
    c.step(ZERO, ZERO, ZERO, ZERO, ZERO)  # sign(0) = 0
    np.testing.assert_array_equal(c.zeta, ZERO)


def test_eps_loss_ignores_errors_inside_the_zone():
    """With loss "eps" and |d1_i| <= eps the subgradient is 0: zeta stays 0 and u has no H a term."""
    c = make(loss="eps", eps=0.5)
    u = c.step([0.4, -0.5, 0.1], ZERO, ZERO, ZERO, ZERO)
    np.testing.assert_array_equal(c.zeta, ZERO)
    np.testing.assert_array_equal(u, ZERO)  # d2 = 0, s = 0, a = 0


def test_boundary_layer_sign():
    # second step of test_first_two_steps_by_hand with boundary 0.05: s = (0.111, -0.01, 0) ->
    # Sign = (clamp(2.22) = 1, -0.2, 0); u_2 = 1.275 * 0.2
    c = make(boundary=0.05)
    c.step([0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.2, 0.1, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 1.0])
    u = c.step([0.3, 0.0, 0.0], [0.1, 0.0, 0.0], [0.25, 0.0, 0.0], ZERO, ZERO)
    np.testing.assert_allclose(u, [-1.2 / 0.51 - 1.275, 1.275 * 0.2, 0.0], rtol=1e-12)


def test_output_clamped_and_dimension():
    c = make(u_min=-0.5, u_max=0.25)
    u = c.step([0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.2, 0.1, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(u, [-0.5, 0.25, 0.25])
    c1 = make(n=1)
    # d1 = 0.1, d2 = -0.4, eta = 0.5 (-0.4) + 0.1 = -0.1, s = 0; u = 0.8/0.5 - 1/0.5 = -0.4
    assert c1.step(0.1, 0.0, 0.0, 0.4, 0.0)[0] == pytest.approx(-0.4, rel=1e-14)
    assert c1.N == 1 and make(n=2).step([0, 0], [0, 0], [0, 0], [0, 0], [0, 0]).shape == (2,)
    with pytest.raises(ValueError, match=r"^x1:"):
        make().step([0.0, 0.0], ZERO, ZERO, ZERO, ZERO)


# -- faults -----------------------------------------------------------------------------------------------------------
def test_non_finite_and_huge_inputs_hold_the_output():
    c = make(u_min=0.5, u_max=2.0)
    bad = [np.nan, 0.0, 0.0]
    np.testing.assert_array_equal(c.step(bad, ZERO, ZERO, ZERO, ZERO), [0.5, 0.5, 0.5])  # clamp(0) before any step
    assert c.fault and c.fault_count == 1 and c.k == 0
    good = ([0.1, 0, 0], ZERO, ZERO, ZERO, ZERO)
    u1 = c.step(*good)
    assert not c.fault and c.k == 1
    z = c.zeta
    for i, val in enumerate((np.inf, -np.inf, np.nan, 2.0 * c.input_bound, -1.7e308)):
        args = [list(a) for a in good]
        args[i % 5][i % 3] = val
        np.testing.assert_array_equal(c.step(*args), u1)
        assert c.fault and c.k == 1 and c.fault_count == 2 + i
        np.testing.assert_array_equal(c.zeta, z)
    c.step(*good)
    assert not c.fault and c.k == 2
    # moderate inputs never fault: 1e150 is within the bound for this configuration
    assert c.input_bound >= 1e150
    c.step([1e150, 0, 0], [-1e150, 0, 0], ZERO, ZERO, [1e150, 0, 0])
    assert not c.fault


def test_input_bound_definition():
    """min(P2(sqrt(DBL_MAX) / (4 N (1 + theta))), P2(DBL_MAX / (2 ((4/theta + 1) + N (c1 + c2)))))."""
    c = make()
    a = 2.0 ** math.floor(math.log2(math.sqrt(1.7976931348623157e308) / (12.0 * 1.5)))
    b = 2.0 ** math.floor(math.log2(1.7976931348623157e308 / (2.0 * (9.0 + 3.0 * 0.75))))
    assert c.input_bound == min(a, b)
    assert make(theta=1e-300).input_bound == 2.0 ** math.floor(math.log2(1.7976931348623157e308 / 8e300))


def test_run_is_repeated_step():
    gen = testing.rng(5)
    rec = [gen.normal(size=(200, 3)) * 0.1 for _ in range(5)]
    rec[0][17, 1] = np.nan
    a, b = make(), make()
    out = a.run(*rec)
    for i in range(200):
        np.testing.assert_array_equal(out[i], b.step(*(r[i] for r in rec)))
    assert a.fault_count == b.fault_count == 1
    with pytest.raises(ValueError, match=r"^X2:"):
        a.run(rec[0], rec[1][:10], *rec[2:])


# -- configuration ----------------------------------------------------------------------------------------------------
INVALID = [
    ("dt", dict(dt=0.0), "OutOfRange"), ("dt", dict(dt=-1e-3), "OutOfRange"), ("dt", dict(dt=math.nan), "NotFinite"),
    ("dt", dict(dt=math.inf), "NotFinite"), ("dt", dict(dt=5e-324), "NotFinite"),
    ("radius", dict(radius=0.0), "OutOfRange"), ("radius", dict(radius=-1.0), "OutOfRange"),
    ("radius", dict(radius=math.nan), "NotFinite"), ("radius", dict(radius=math.inf), "NotFinite"),
    ("theta", dict(theta=0.0), "OutOfRange"), ("theta", dict(theta=math.inf), "NotFinite"),
    ("c0", dict(c0=-1.0), "OutOfRange"), ("c0", dict(c0=math.nan), "NotFinite"),
    ("c1", dict(c1=-0.1), "OutOfRange"), ("c2", dict(c2=math.inf), "NotFinite"),
    ("rho", dict(rho=-1e-9), "OutOfRange"), ("rho", dict(rho=math.nan), "NotFinite"),
    ("loss", dict(loss="l2"), "OutOfRange"),
    ("eps", dict(loss="eps", eps=-0.1), "OutOfRange"), ("eps", dict(eps=math.nan), "NotFinite"),
    ("boundary", dict(boundary=-1.0), "OutOfRange"), ("boundary", dict(boundary=math.inf), "NotFinite"),
    ("u_min", dict(u_min=1.0, u_max=0.0), "NotOrdered"), ("u_min", dict(u_min=1.0, u_max=1.0), "NotOrdered"),
    ("u_min", dict(u_min=math.nan), "NotFinite"), ("u_max", dict(u_max=math.nan), "NotFinite"),
    ("u_min", dict(u_min=math.inf, u_max=math.inf), "NotFinite"), ("u_min", dict(u_min=-math.inf), "NotFinite"),
    ("u_max", dict(u_max=math.inf), "NotFinite"), ("u_max", dict(u_min=1.0, u_max=-math.inf), "NotFinite"),
]


@pytest.mark.parametrize("fld,over,status", INVALID, ids=[f"{f}-{i}" for i, (f, _, _) in enumerate(INVALID)])
def test_bad_configuration_names_its_field(fld, over, status):
    with pytest.raises(ValueError, match=rf"^{fld}:") as exc:
        make(**over)
    assert isinstance(exc.value, ConfigError)
    assert (exc.value.field, exc.value.status) == (fld, status)


def test_first_failure_in_field_order_and_types():
    with pytest.raises(ValueError, match=r"^radius:"):
        make(radius=-1.0, theta=-1.0, u_min=2.0, u_max=1.0)
    with pytest.raises(TypeError, match=r"^loss:"):
        make(loss=1)
    with pytest.raises(TypeError, match=r"^c0:"):
        make(c0="1")
    with pytest.raises(ValueError, match=r"^n:"):
        make(n=4)
    with pytest.raises(ValueError, match=r"^n:"):
        make(n=0)
    # "no limit" is the widest finite pair (the default); an infinite limit is refused naming its side
    with pytest.raises(ValueError, match=r"^u_min:"):
        make(u_min=-math.inf, u_max=1.0)
    assert make(u_min=-sys.float_info.max, u_max=1.0).config["u_max"] == 1.0
    assert make().config == dict(GOOD, loss="l1", eps=0.0, boundary=0.0, u_min=-sys.float_info.max,
                                 u_max=sys.float_info.max)
