"""Time-optimal trajectories (Jalili & Olgac 1998, eq. 23-25): flexctl.trajectory.TimeOptimal
against the closed forms, its jerk-limited variant, and flexctl._core.TimeOptimalTrajectory against both."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flexctl import _core
from flexctl.trajectory import TimeOptimal

distances = st.floats(-50.0, 50.0).filter(lambda d: abs(d) > 1e-6)
inertias = st.floats(1e-4, 1e3)
bounds = st.floats(1e-2, 1e2)
gammas = st.floats(0.05, 200.0)
log_jerks = st.floats(-3.0, 9.0)


def ends(p: TimeOptimal, t: float, rel: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Left and right values of the profile at t (the left one a hair earlier)."""
    h = rel * max(p.duration, 1e-300)
    return p.sample(t - h)[0], p.sample(t)[0]


# -- bang-bang ---------------------------------------------------------------------------------------------------
@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas)
def test_duration_closed_form(d, inertia, u_max, gamma):
    p = TimeOptimal(d, inertia, u_max, gamma)
    assert p.duration == pytest.approx(2.0 * math.sqrt(gamma * inertia * abs(d) / u_max), rel=1e-14)
    assert p.peak_acceleration == pytest.approx(u_max / (gamma * inertia), rel=1e-14)
    assert p.peak_velocity == pytest.approx(p.peak_acceleration * p.duration / 2, rel=1e-13)


@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas)
def test_bang_bang_matches_eq23(d, inertia, u_max, gamma):
    p = TimeOptimal(d, inertia, u_max, gamma)
    ts, a, sg = p.duration, u_max / (gamma * inertia), math.copysign(1.0, d)
    t = np.linspace(-0.1 * ts, 1.2 * ts, 397)
    x = p.sample(t)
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
    p = TimeOptimal(d, inertia, u_max, gamma)
    v_peak = p.peak_velocity
    for t in (0.0, p.duration / 2, p.duration):
        left, right = ends(p, t)
        assert left[0] == pytest.approx(right[0], rel=1e-8, abs=1e-8 * abs(d))
        assert left[1] == pytest.approx(right[1], abs=1e-8 * v_peak)
    left, right = ends(p, p.duration / 2)
    assert right[0] == pytest.approx(d / 2, rel=1e-13)
    assert right[1] == pytest.approx(math.copysign(v_peak, d), rel=1e-13)
    assert left[2] == -right[2]  # the jump of 2a at the switch that the jerk limit removes
    np.testing.assert_array_equal(p.sample(p.duration)[0], [d, 0, 0, 0, 0])


def test_derivative_columns_are_derivatives():
    # Central differences of each column reproduce the next one away from the switching instants.
    for kw in (dict(), dict(jerk_max=40.0), dict(jerk_max=2000.0)):
        p = TimeOptimal(0.8, 2.0, 3.0, gamma=1.5, **kw)
        t = np.linspace(0.0, p.duration, 20001)[1:-1]
        h = 1e-6 * p.duration
        lo, mid, hi = p.sample(t - h), p.sample(t), p.sample(t + h)
        knots = [p.jerk_time, p.jerk_time + p.constant_acceleration_time, p.duration / 2]
        knots += [p.duration - k for k in knots]
        away = np.min(np.abs(t[:, None] - np.array(knots)[None, :]), axis=1) > 2 * h
        for col in range(3):
            fd = (hi[:, col] - lo[:, col]) / (2 * h)
            scale = np.max(np.abs(mid[:, col + 1])) + 1e-300
            assert np.max(np.abs(fd - mid[:, col + 1])[away]) <= 1e-5 * scale, (kw, col)


def test_gamma_zero_is_the_raw_step():
    p = TimeOptimal(-1.25, 3.0, 2.0, gamma=0.0)
    assert p.duration == 0.0
    assert math.isinf(p.peak_acceleration)
    x = p.sample([-1e-9, 0.0, 1e-9, 5.0])
    np.testing.assert_array_equal(x[0], 0.0)
    np.testing.assert_array_equal(x[1:], [[-1.25, 0, 0, 0, 0]] * 3)
    cpp = _core.TimeOptimalTrajectory(-1.25, 3.0, 2.0, gamma=0.0)
    assert cpp.duration == 0.0
    np.testing.assert_array_equal(cpp.run(3), [[-1.25, 0, 0, 0, 0]] * 3)


def test_zero_distance_and_backwards():
    for kw in (dict(), dict(jerk_max=5.0)):
        p = TimeOptimal(0.0, 1.0, 1.0, **kw)
        assert p.duration == 0.0
        np.testing.assert_array_equal(p.sample([0.0, 1.0]), 0.0)
        fwd, back = TimeOptimal(0.7, 1.0, 1.0, **kw), TimeOptimal(-0.7, 1.0, 1.0, **kw)
        t = np.linspace(-0.1, 2.0, 301)
        np.testing.assert_array_equal(back.sample(t), -fwd.sample(t))


def test_sample_shapes_and_order():
    p = TimeOptimal(1.0, 1.0, 1.0)
    assert p.sample(0.3).shape == (1, 5)
    assert p.sample([0.1, 0.2, 0.3], order=0).shape == (3, 1)
    assert p.sample(np.arange(7) * 0.1, order=2).shape == (7, 3)
    np.testing.assert_array_equal(p.sample([0.3, 0.4], order=2), p.sample([0.3, 0.4])[:, :3])
    with pytest.raises(ValueError, match="^order"):
        p.sample(0.1, order=5)
    with pytest.raises(TypeError, match="^order"):
        p.sample(0.1, order=1.0)
    with pytest.raises(ValueError, match="^t"):
        p.sample(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="^t"):
        p.sample(math.nan)
    np.testing.assert_array_equal(p.sample([-math.inf, math.inf]), [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0]])


def test_seed_hub_beam_settling_times():
    # I_t = 4.075e-3 kg m^2, theta_d = pi/2, |T| <= 1 N m: t_s = 0.16 s (gamma = 1), 1.6 s (gamma = 100).
    for gamma, ts in ((1.0, 0.16), (100.0, 1.6)):
        assert TimeOptimal(math.pi / 2, 4.075e-3, 1.0, gamma).duration == pytest.approx(ts, rel=2e-3)


# -- jerk-limited -------------------------------------------------------------------------------------------------
@given(d=distances, inertia=inertias, u_max=bounds, gamma=gammas, log_j=log_jerks)
def test_jerk_limited_bounds_and_continuity(d, inertia, u_max, gamma, log_j):
    a = u_max / (gamma * inertia)
    jm = 10.0**log_j * a  # scaled to the plant so both cases (a reached or not) occur
    p = TimeOptimal(d, inertia, u_max, gamma, jerk_max=jm)
    bb = TimeOptimal(d, inertia, u_max, gamma)
    assert p.duration >= bb.duration * (1 - 1e-14)
    t = np.linspace(-0.05 * p.duration, 1.05 * p.duration, 2001)
    x = p.sample(t)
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
        assert left[1] == pytest.approx(right[1], abs=1e-9 * p.peak_velocity)
        assert left[2] == pytest.approx(right[2], abs=1e-9 * ap + 2e-11 * p.duration * jm)
    np.testing.assert_array_equal(p.sample(p.duration)[0], [d, 0, 0, 0, 0])
    assert p.sample(p.duration / 2)[0, 0] == pytest.approx(d / 2, rel=1e-12)


def test_jerk_limited_tends_to_bang_bang():
    bb = TimeOptimal(math.pi / 2, 4.075e-3, 1.0)
    prev = math.inf
    for jm in 10.0 ** np.arange(2, 13):
        p = TimeOptimal(math.pi / 2, 4.075e-3, 1.0, jerk_max=jm)
        assert bb.duration <= p.duration <= prev
        prev = p.duration
    # duration = t_s + Tj + O(Tj^2 / t_s) with Tj = a / J
    assert prev - bb.duration == pytest.approx(bb.peak_acceleration / jm, rel=1e-4)
    assert prev == pytest.approx(bb.duration, rel=1e-8)
    t = np.linspace(0, bb.duration, 1001)
    a, tj = bb.peak_acceleration, p.jerk_time
    np.testing.assert_allclose(p.sample(t)[:, 0], bb.sample(t)[:, 0], rtol=0, atol=a * tj * bb.duration)
    np.testing.assert_allclose(p.sample(t)[:, 1], bb.sample(t)[:, 1], rtol=0, atol=a * tj)


def test_jerk_limited_closed_form_small_case():
    # a = 1, J = 2: threshold 2 a^3 / J^2 = 0.5. D = 3: Tj = 0.5, Ta root of Ta^2 + 1.5 Ta + 0.5 - 3 = 0.
    p = TimeOptimal(3.0, 1.0, 1.0, jerk_max=2.0)
    ta = np.max(np.roots([1.0, 1.5, 0.5 - 3.0]).real)
    assert p.jerk_time == 0.5 and p.constant_acceleration_time == pytest.approx(ta, rel=1e-14)
    assert p.duration == pytest.approx(2.0 + 2 * ta, rel=1e-14)
    # D = 0.25: Tj = cbrt(0.25 / 4), a_p = J Tj.
    q = TimeOptimal(0.25, 1.0, 1.0, jerk_max=2.0)
    assert q.jerk_time == pytest.approx(0.0625 ** (1 / 3), rel=1e-15)
    assert q.peak_acceleration == pytest.approx(2 * 0.0625 ** (1 / 3), rel=1e-15)
    # Integrating the sampled jerk three times reproduces the position (the pieces fit together).
    t = np.linspace(0.0, p.duration, 400001)
    x = p.sample(t)
    dt = t[1] - t[0]
    acc = np.concatenate([[0.0], np.cumsum((x[1:, 3] + x[:-1, 3]) / 2) * dt])
    vel = np.concatenate([[0.0], np.cumsum((acc[1:] + acc[:-1]) / 2) * dt])
    pos = np.concatenate([[0.0], np.cumsum((vel[1:] + vel[:-1]) / 2) * dt])
    np.testing.assert_allclose(acc, x[:, 2], atol=1e-4)
    np.testing.assert_allclose(vel, x[:, 1], atol=1e-4)
    np.testing.assert_allclose(pos, x[:, 0], atol=1e-4)


def test_gamma_zero_with_jerk_limit_is_pure_jerk():
    p = TimeOptimal(2.0, 1.0, 1.0, gamma=0.0, jerk_max=4.0)
    tj = (2.0 / 8.0) ** (1 / 3)
    assert p.constant_acceleration_time == 0.0
    assert p.duration == pytest.approx(4 * tj, rel=1e-15)
    x = p.sample(np.linspace(0, p.duration, 1001))
    assert np.max(np.abs(x[:, 3])) == 4.0


# -- C++ core == Python ------------------------------------------------------------------------------------------
def assert_same(cpp: np.ndarray, ref: np.ndarray, p: TimeOptimal, jm: float | None):
    """Column-wise <= 1e-12 relative, relative to the column's scale (|D|, v_peak, a_p, J)."""
    ap = p.peak_acceleration if math.isfinite(p.peak_acceleration) else 0.0
    scale = np.array([abs(p.distance), p.peak_velocity if math.isfinite(p.peak_velocity) else 0.0, ap, jm or 0.0, 1.0])
    err = np.abs(cpp - ref)
    assert np.all(err <= 1e-12 * np.abs(ref) + 1e-12 * scale), np.max(err / (scale + 1e-300), axis=0)


@given(d=st.floats(-20.0, 20.0), inertia=inertias, u_max=bounds, gamma=st.one_of(st.just(0.0), gammas),
       log_j=st.one_of(st.none(), log_jerks), dt=st.sampled_from([1e-3, 2.5e-4, 1.0 / 3000.0, 0.01]))
def test_cpp_equals_reference(d, inertia, u_max, gamma, log_j, dt):
    a = u_max / (gamma * inertia) if gamma > 0 else 1.0
    jm = None if log_j is None else 10.0**log_j * a
    ref = TimeOptimal(d, inertia, u_max, gamma, jerk_max=jm)
    cpp = _core.TimeOptimalTrajectory(d, inertia, u_max, gamma=gamma, dt=dt, jerk_max=jm)
    assert cpp.duration == pytest.approx(ref.duration, rel=1e-14, abs=0.0)
    assert cpp.peak_acceleration == pytest.approx(ref.peak_acceleration, rel=1e-14, abs=0.0)
    n = int(min(ref.duration / dt, 20000)) + 5
    k = np.arange(n)
    want = ref.sample(k * dt)
    assert_same(cpp.run(n), want, ref, jm)
    assert cpp.index == n
    assert_same(cpp.sample(k), want, ref, jm)
    # far past the end, and one step continuing the counter
    assert_same(cpp.sample(np.array([n + 10**6])), ref.sample((n + 10**6) * dt), ref, jm)
    assert_same(cpp.step()[None, :], ref.sample(n * dt), ref, jm)
    cpp.reset()
    assert cpp.index == 0
    assert_same(cpp.step()[None, :], ref.sample(0.0), ref, jm)


def test_cpp_api():
    cpp = _core.TimeOptimalTrajectory(1.0, 1.0, 1.0, dt=0.25)
    assert cpp.duration == 2.0 and cpp.dt == 0.25 and cpp.index == 0
    assert cpp.step().shape == (5,)
    assert cpp.run(3).shape == (3, 5) and cpp.index == 4
    np.testing.assert_array_equal(cpp.sample(4), [[0.5, 1.0, -1.0, 0.0, 0.0]])
    assert cpp.sample(np.array([], dtype=np.int64)).shape == (0, 5)
    assert cpp.index == 4  # sample() does not move the counter
    with pytest.raises(ValueError, match="^k"):
        cpp.sample(-1)
    with pytest.raises(TypeError, match="^k"):
        cpp.sample(np.array([0.5]))
    with pytest.raises(ValueError, match="^n"):
        cpp.run(-1)


# -- validation ---------------------------------------------------------------------------------------------------
def test_validation_dt_and_types():
    for dt in (0.0, -1e-3, math.nan):
        with pytest.raises(ValueError, match="^dt:"):
            _core.TimeOptimalTrajectory(1.0, 1.0, 1.0, dt=dt)
    with pytest.raises(TypeError, match="^distance"):
        TimeOptimal("1", 1.0, 1.0)
    with pytest.raises(TypeError):
        _core.TimeOptimalTrajectory("1", 1.0, 1.0)
    with pytest.raises(TypeError, match="^jerk_max"):
        TimeOptimal(1.0, 1.0, 1.0, jerk_max="fast")
