"""The time-optimal trajectory's twin, flexctl.reference.TimeOptimalTrajectory (Jalili & Olgac 1998, eq. 23-25),
against the closed forms: the bang-bang duration and profile of eq. 23, continuity at the switch and the end, the
derivative chain (each column the derivative of the one before), the jerk-limited variant's bounds, phases and
limit, and the triple integration of its jerk. The core against the twin: test_time_optimal_trajectory_core.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flexctl.reference import TimeOptimalTrajectory as TrajectoryTwin
from flexctl.reference.time_optimal_trajectory import at

distances = st.floats(-50.0, 50.0).filter(lambda d: abs(d) > 1e-6)
inertias = st.floats(1e-4, 1e3)
bounds = st.floats(1e-2, 1e2)
gammas = st.floats(0.05, 200.0)
log_jerks = st.floats(-3.0, 9.0)


def ends(p: TrajectoryTwin, t: float, rel: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Left and right values of the profile at t (the left one a hair earlier)."""
    h = rel * max(p.duration, 1e-300)
    return at(p, t - h)[0], at(p, t)[0]


# -- bang-bang ---------------------------------------------------------------------------------------------------
@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas)
def test_duration_closed_form(d, inertia, u_max, gamma):
    p = TrajectoryTwin(d, inertia, u_max, gamma)
    assert p.duration == pytest.approx(2.0 * math.sqrt(gamma * inertia * abs(d) / u_max), rel=1e-14)
    assert p.peak_acceleration == pytest.approx(u_max / (gamma * inertia), rel=1e-14)
    peak_velocity = at(p, p.duration / 2)[0, 1]  # at the switch
    assert peak_velocity == pytest.approx(math.copysign(p.peak_acceleration * p.duration / 2, d), rel=1e-13)


@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas)
def test_bang_bang_matches_eq23(d, inertia, u_max, gamma):
    p = TrajectoryTwin(d, inertia, u_max, gamma)
    ts, a, sg = p.duration, u_max / (gamma * inertia), math.copysign(1.0, d)
    t = np.linspace(-0.1 * ts, 1.2 * ts, 397)
    x = at(p, t)
    first, second, after = (t >= 0) & (t < ts / 2), (t >= ts / 2) & (t < ts), t >= ts
    want = np.zeros_like(t)
    want[first] = a * t[first] ** 2 / 2
    want[second] = abs(d) - a * (ts - t[second]) ** 2 / 2
    want[after] = abs(d)
    np.testing.assert_allclose(x[:, 0], sg * want, rtol=1e-12, atol=1e-12 * abs(d))
    acc = np.where(first, a, np.where(second, -a, 0.0))
    np.testing.assert_array_equal(x[:, 2], sg * acc)
    assert np.all(np.abs(x[:, 2]) <= a)  # the actuator bound |u| = gamma I |x''| <= u_max
    np.testing.assert_array_equal(x[:, 3:], 0.0)  # jerk and snap of bang-bang are impulses: reported as 0
    np.testing.assert_array_equal(x[t < 0], 0.0)


@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas)
def test_bang_bang_continuity_at_switch_and_end(d, inertia, u_max, gamma):
    p = TrajectoryTwin(d, inertia, u_max, gamma)
    v_peak = p.peak_acceleration * p.duration / 2
    for t in (0.0, p.duration / 2, p.duration):
        left, right = ends(p, t)
        assert left[0] == pytest.approx(right[0], rel=1e-8, abs=1e-8 * abs(d))
        assert left[1] == pytest.approx(right[1], abs=1e-8 * v_peak)
    left, right = ends(p, p.duration / 2)
    assert right[0] == pytest.approx(d / 2, rel=1e-13)
    assert right[1] == pytest.approx(math.copysign(v_peak, d), rel=1e-13)
    assert left[2] == -right[2]  # the jump of 2a at the switch that the jerk limit removes
    np.testing.assert_array_equal(at(p, p.duration)[0], [d, 0, 0, 0, 0])


def test_derivative_columns_are_derivatives():
    # Central differences of each column reproduce the next one away from the switching instants.
    for kw in (dict(), dict(jerk_max=40.0), dict(jerk_max=2000.0)):
        p = TrajectoryTwin(0.8, 2.0, 3.0, gamma=1.5, **kw)
        t = np.linspace(0.0, p.duration, 20001)[1:-1]
        h = 1e-6 * p.duration
        lo, mid, hi = at(p, t - h), at(p, t), at(p, t + h)
        knots = [p.jerk_time, p.jerk_time + p.constant_acceleration_time, p.duration / 2]
        knots += [p.duration - k for k in knots]
        away = np.min(np.abs(t[:, None] - np.array(knots)[None, :]), axis=1) > 2 * h
        for col in range(3):
            fd = (hi[:, col] - lo[:, col]) / (2 * h)
            scale = np.max(np.abs(mid[:, col + 1])) + 1e-300
            assert np.max(np.abs(fd - mid[:, col + 1])[away]) <= 1e-5 * scale, (kw, col)


def test_zero_distance_and_backwards():
    for kw in (dict(), dict(jerk_max=5.0)):
        p = TrajectoryTwin(0.0, 1.0, 1.0, **kw)
        assert p.duration == 0.0
        np.testing.assert_array_equal(at(p, [0.0, 1.0]), 0.0)
        fwd, back = TrajectoryTwin(0.7, 1.0, 1.0, **kw), TrajectoryTwin(-0.7, 1.0, 1.0, **kw)
        t = np.linspace(-0.1, 2.0, 301)
        np.testing.assert_array_equal(at(back, t), -at(fwd, t))


def test_sample_shapes_and_order():
    p = TrajectoryTwin(1.0, 1.0, 1.0)
    assert at(p, 0.3).shape == (1, 5)
    assert at(p, [0.1, 0.2, 0.3], order=0).shape == (3, 1)
    assert at(p, np.arange(7) * 0.1, order=2).shape == (7, 3)
    np.testing.assert_array_equal(at(p, [0.3, 0.4], order=2), at(p, [0.3, 0.4])[:, :3])
    with pytest.raises(ValueError, match="^order"):
        at(p, 0.1, order=5)
    with pytest.raises(TypeError, match="^order"):
        at(p, 0.1, order=1.0)
    with pytest.raises(ValueError, match="^t"):
        at(p, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="^t"):
        at(p, math.nan)
    np.testing.assert_array_equal(at(p, [-math.inf, math.inf]), [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0]])


def test_seed_hub_beam_settling_times():
    # I_t = 4.075e-3 kg m^2, theta_d = pi/2, |T| <= 1 N m: t_s = 0.16 s (gamma = 1), 1.6 s (gamma = 100).
    for gamma, ts in ((1.0, 0.16), (100.0, 1.6)):
        assert TrajectoryTwin(math.pi / 2, 4.075e-3, 1.0, gamma).duration == pytest.approx(ts, rel=2e-3)


# -- jerk-limited -------------------------------------------------------------------------------------------------
@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas, log_j=log_jerks)
def test_jerk_limited_bounds_and_continuity(d, inertia, u_max, gamma, log_j):
    a = u_max / (gamma * inertia)
    jm = 10.0**log_j * a  # scaled to the plant so both cases (a reached or not) occur
    p = TrajectoryTwin(d, inertia, u_max, gamma, jerk_max=jm)
    bb = TrajectoryTwin(d, inertia, u_max, gamma)
    assert p.duration >= bb.duration * (1 - 1e-14)
    t = np.linspace(-0.05 * p.duration, 1.05 * p.duration, 2001)
    x = at(p, t)
    assert np.all(np.abs(x[:, 2]) <= a * (1 + 1e-12))
    assert np.all(np.abs(x[:, 3]) <= jm)
    # |D| = a_p (Tj + Ta)(2 Tj + Ta); the reduced case exactly when |D| < 2 a^3 / J^2
    tj, ta, ap = p.jerk_time, p.constant_acceleration_time, p.peak_acceleration
    assert ap * (tj + ta) * (2 * tj + ta) == pytest.approx(abs(d), rel=1e-12)
    if abs(d) >= 2 * a**3 / jm**2 * (1 + 1e-9):
        assert ap == a and tj == pytest.approx(a / jm, rel=1e-15) and ta > 0
    elif abs(d) < 2 * a**3 / jm**2 * (1 - 1e-9):
        assert ta == 0.0 and ap < a and ap == pytest.approx(jm * tj, rel=1e-15)
    # continuity of position, velocity and (jerk-limited) acceleration at every phase boundary
    for b in (0.0, tj, tj + ta, p.duration / 2, p.duration - tj - ta, p.duration - tj, p.duration):
        left, right = ends(p, b, rel=1e-11)
        assert left[0] == pytest.approx(right[0], abs=1e-9 * abs(d))
        assert left[1] == pytest.approx(right[1], abs=1e-9 * ap * (tj + ta))
        assert left[2] == pytest.approx(right[2], abs=1e-9 * ap + 2e-11 * p.duration * jm)
    np.testing.assert_array_equal(at(p, p.duration)[0], [d, 0, 0, 0, 0])
    assert at(p, p.duration / 2)[0, 0] == pytest.approx(d / 2, rel=1e-12)


def test_jerk_limited_tends_to_bang_bang():
    bb = TrajectoryTwin(math.pi / 2, 4.075e-3, 1.0)
    prev = math.inf
    for jm in 10.0 ** np.arange(2, 13):
        p = TrajectoryTwin(math.pi / 2, 4.075e-3, 1.0, jerk_max=jm)
        assert bb.duration <= p.duration <= prev
        prev = p.duration
    # duration = t_s + Tj + O(Tj^2 / t_s) with Tj = a / J
    assert prev - bb.duration == pytest.approx(bb.peak_acceleration / jm, rel=1e-4)
    assert prev == pytest.approx(bb.duration, rel=1e-8)
    t = np.linspace(0, bb.duration, 1001)
    a, tj = bb.peak_acceleration, p.jerk_time
    np.testing.assert_allclose(at(p, t)[:, 0], at(bb, t)[:, 0], rtol=0, atol=a * tj * bb.duration)
    np.testing.assert_allclose(at(p, t)[:, 1], at(bb, t)[:, 1], rtol=0, atol=a * tj)


def test_jerk_limited_closed_form_small_case():
    # a = 1, J = 2: threshold 2 a^3 / J^2 = 0.5. D = 3: Tj = 0.5, Ta root of Ta^2 + 1.5 Ta + 0.5 - 3 = 0.
    p = TrajectoryTwin(3.0, 1.0, 1.0, jerk_max=2.0)
    ta = np.max(np.roots([1.0, 1.5, 0.5 - 3.0]).real)
    assert p.jerk_time == 0.5 and p.constant_acceleration_time == pytest.approx(ta, rel=1e-14)
    assert p.duration == pytest.approx(2.0 + 2 * ta, rel=1e-14)
    # D = 0.25: Tj = cbrt(0.25 / 4), a_p = J Tj.
    q = TrajectoryTwin(0.25, 1.0, 1.0, jerk_max=2.0)
    assert q.jerk_time == pytest.approx(0.0625 ** (1 / 3), rel=1e-15)
    assert q.peak_acceleration == pytest.approx(2 * 0.0625 ** (1 / 3), rel=1e-15)
    # Integrating the sampled jerk three times reproduces the position (the pieces fit together).
    t = np.linspace(0.0, p.duration, 400001)
    x = at(p, t)
    dt = t[1] - t[0]
    acc = np.concatenate([[0.0], np.cumsum((x[1:, 3] + x[:-1, 3]) / 2) * dt])
    vel = np.concatenate([[0.0], np.cumsum((acc[1:] + acc[:-1]) / 2) * dt])
    pos = np.concatenate([[0.0], np.cumsum((vel[1:] + vel[:-1]) / 2) * dt])
    np.testing.assert_allclose(acc, x[:, 2], atol=1e-4)
    np.testing.assert_allclose(vel, x[:, 1], atol=1e-4)
    np.testing.assert_allclose(pos, x[:, 0], atol=1e-4)


def test_gamma_zero_with_jerk_limit_is_pure_jerk():
    p = TrajectoryTwin(2.0, 1.0, 1.0, gamma=0.0, jerk_max=4.0)
    tj = (2.0 / 8.0) ** (1 / 3)
    assert p.constant_acceleration_time == 0.0
    assert p.duration == pytest.approx(4 * tj, rel=1e-15)
    x = at(p, np.linspace(0, p.duration, 1001))
    assert np.max(np.abs(x[:, 3])) == 4.0


# -- rejections name the field ---------------------------------------------------------------------------------
def test_twin_is_named_after_the_core():
    assert TrajectoryTwin(1.0, 1.0, 1.0).duration == pytest.approx(2.0)
    assert repr(TrajectoryTwin(1.0, 1.0, 1.0)).startswith("TimeOptimalTrajectory(")


@pytest.mark.parametrize("kw, name", [
    (dict(distance=1.0, inertia=1e300, u_max=1e-300), "u_max"),  # a underflows to 0
    (dict(distance=1.0, inertia=1.0, u_max=1e-310), "u_max"),  # a subnormal
    (dict(distance=1.0, inertia=1e-300, u_max=1e300, gamma=1e-10), "u_max"),  # a overflows
    (dict(distance=1.0, inertia=1e-200, u_max=1.0, gamma=1e-200), "u_max"),  # gamma * inertia underflows to 0
    # individually valid, the plan does not reproduce the move (positions 1e68 x D before the fix)
    (dict(distance=1e-300, inertia=3.79e145, u_max=2.77e152, gamma=2.9e-122, jerk_max=1.797e308), "distance"),
    (dict(distance=math.nan, inertia=1.0, u_max=1.0), "distance"),
    (dict(distance=1.0, inertia=0.0, u_max=1.0), "inertia"),
    (dict(distance=1.0, inertia=1.0, u_max=math.inf), "u_max"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, gamma=-1.0), "gamma"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, jerk_max=0.0), "jerk_max"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, dt=0.0), "dt"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, dt=math.nan), "dt"),
])
def test_twin_rejections_name_the_field(kw, name):
    with pytest.raises(ValueError, match="^" + name + ":") as exc:
        TrajectoryTwin(**kw)
    assert exc.value.field == name
    if name == "u_max" and "inertia" in kw and kw["u_max"] < math.inf:
        assert "u_max / (gamma * inertia) must be a normal finite number" in str(exc.value)
    if name == "distance" and math.isfinite(kw["distance"]):
        assert "not representable at this scale" in str(exc.value)


def test_twin_accepts_extreme_but_representable_moves():
    for kw in (dict(distance=0.0, inertia=1e300, u_max=1e-300, gamma=0.0), dict(distance=-1e-300, inertia=1.0,
               u_max=1.0), dict(distance=1e300, inertia=1.0, u_max=1.0, jerk_max=1e-3), dict(distance=2.0, inertia=1.0,
               u_max=1.0, gamma=0.0, jerk_max=4.0), dict(distance=1.0, inertia=1.0, u_max=1.0, dt=1e-3)):
        p = TrajectoryTwin(**kw)
        s = at(p, np.linspace(0.0, p.duration, 101))
        assert np.all(np.isfinite(s))
        assert np.all(np.abs(s[:, 0]) <= abs(kw["distance"]) * (1 + 1e-9))
    assert TrajectoryTwin(1.0, 1.0, 1.0, dt=1e-3).dt == 1e-3
