"""flexctl._core.TimeOptimalTrajectory (Jalili & Olgac 1998, eq. 23-25) against its twin
flexctl.reference.TimeOptimalTrajectory (whose closed forms test_time_optimal_trajectory_reference.py checks): the
raw step of gamma = 0, every sample and the counter over random moves, the API and its argument checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from contract import INF, NAN, SHAPE, VALUE, Row, example_values, traj_reference
from hypothesis import given
from hypothesis import strategies as st
from test_time_optimal_trajectory_reference import bounds, gammas, inertias, log_jerks

from flexctl import _core
from flexctl.reference import TimeOptimalTrajectory as TrajectoryTwin
from flexctl.reference.time_optimal_trajectory import at


def test_gamma_zero_is_the_raw_step():
    p = TrajectoryTwin(-1.25, 3.0, 2.0, gamma=0.0)
    assert p.duration == 0.0
    assert math.isinf(p.peak_acceleration)
    x = at(p, [-1e-9, 0.0, 1e-9, 5.0])
    np.testing.assert_array_equal(x[0], 0.0)
    np.testing.assert_array_equal(x[1:], [[-1.25, 0, 0, 0, 0]] * 3)
    cpp = _core.TimeOptimalTrajectory(-1.25, 3.0, 2.0, gamma=0.0)
    assert cpp.duration == 0.0
    np.testing.assert_array_equal(cpp.run(3), [[-1.25, 0, 0, 0, 0]] * 3)


# -- C++ core == Python ------------------------------------------------------------------------------------------
def assert_same(cpp: np.ndarray, ref: np.ndarray, p: TrajectoryTwin, jm: float | None):
    """Column-wise <= 1e-12 relative, relative to the column's scale (|D|, v_peak, a_p, J)."""
    ap = p.peak_acceleration if math.isfinite(p.peak_acceleration) else 0.0
    vp = p.peak_acceleration * (p.jerk_time + p.constant_acceleration_time)  # a_p (Tj + Ta), NaN for the raw step
    scale = np.array([abs(p.distance), vp if math.isfinite(vp) else 0.0, ap, jm or 0.0, 1.0])
    err = np.abs(cpp - ref)
    assert np.all(err <= 1e-12 * np.abs(ref) + 1e-12 * scale), np.max(err / (scale + 1e-300), axis=0)


@given(d=st.floats(-20.0, 20.0), inertia=inertias, u_max=bounds, gamma=st.one_of(st.just(0.0), gammas),
       log_j=st.one_of(st.none(), log_jerks), dt=st.sampled_from([1e-3, 2.5e-4, 1.0 / 3000.0, 0.01]))
def test_cpp_equals_reference(d, inertia, u_max, gamma, log_j, dt):
    a = u_max / (gamma * inertia) if gamma > 0 else 1.0
    jm = None if log_j is None else 10.0**log_j * a
    ref = TrajectoryTwin(d, inertia, u_max, gamma, jerk_max=jm)
    cpp = _core.TimeOptimalTrajectory(d, inertia, u_max, gamma=gamma, dt=dt, jerk_max=jm)
    assert cpp.duration == pytest.approx(ref.duration, rel=1e-14, abs=0.0)
    assert cpp.peak_acceleration == pytest.approx(ref.peak_acceleration, rel=1e-14, abs=0.0)
    n = int(min(ref.duration / dt, 20000)) + 5
    k = np.arange(n)
    want = at(ref, k * dt)
    assert_same(cpp.run(n), want, ref, jm)
    assert cpp.index == n
    assert_same(cpp.sample(k), want, ref, jm)
    # far past the end, and one step continuing the counter
    assert_same(cpp.sample(np.array([n + 10**6])), at(ref, (n + 10**6) * dt), ref, jm)
    assert_same(cpp.step()[None, :], at(ref, n * dt), ref, jm)
    cpp.reset()
    assert cpp.index == 0
    assert_same(cpp.step()[None, :], at(ref, 0.0), ref, jm)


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
        TrajectoryTwin("1", 1.0, 1.0)
    with pytest.raises(TypeError):
        _core.TimeOptimalTrajectory("1", 1.0, 1.0)
    with pytest.raises(TypeError, match="^jerk_max"):
        TrajectoryTwin(1.0, 1.0, 1.0, jerk_max="fast")


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
TRAJ_GOOD = dict(distance=1.3, inertia=2.0, u_max=1.0, gamma=20.0, dt=1e-3, jerk_max=None)


def traj_run(obj, t):
    return np.asarray(obj.run(t))


def traj_run_ref(twin, t):
    return np.asarray(twin.sample(np.arange(t)))


TRAJ_INVALID = (
    ("distance", dict(distance=NAN), VALUE, "both"),
    ("distance", dict(distance=INF), VALUE, "both"),
    ("distance", dict(distance=-INF), VALUE, "both"),
    ("inertia", dict(inertia=0.0), VALUE, "both"),
    ("inertia", dict(inertia=-2.0), VALUE, "both"),
    ("inertia", dict(inertia=INF), VALUE, "both"),
    ("inertia", dict(inertia=NAN), VALUE, "both"),
    ("u_max", dict(u_max=0.0), VALUE, "both"),
    ("u_max", dict(u_max=-1.0), VALUE, "both"),
    ("u_max", dict(u_max=NAN), VALUE, "both"),
    ("u_max", dict(u_max=INF), VALUE, "both"),
    ("gamma", dict(gamma=-0.1), VALUE, "both"),
    ("gamma", dict(gamma=INF), VALUE, "both"),
    ("gamma", dict(gamma=NAN), VALUE, "both"),
    ("jerk_max", dict(jerk_max=0.0), SHAPE, "both"),  # 0 is "no limit" in C++: from Python that is None
    ("jerk_max", dict(jerk_max=-3.0), VALUE, "both"),
    ("jerk_max", dict(jerk_max=NAN), VALUE, "both"),
    ("jerk_max", dict(jerk_max=INF), VALUE, "both"),
    ("dt", dict(dt=0.0), VALUE, "core"),
    ("dt", dict(dt=-1e-3), VALUE, "core"),
    ("dt", dict(dt=NAN), VALUE, "core"),
    ("dt", dict(dt=INF), VALUE, "core"),
    # u_max / (gamma inertia) not a normal finite number: underflow, gamma inertia underflowing, overflowing
    ("u_max", dict(u_max=1e-300, inertia=1e300), VALUE, "both"),
    ("u_max", dict(inertia=1e-200, gamma=1e-200), VALUE, "both"),
    ("u_max", dict(distance=1e300, inertia=1e300, gamma=1e10), VALUE, "both"),
    # the plan cannot reproduce the move at this scale (positions would leave [0, D] by 1e68 x D)
    ("distance", dict(distance=1e-300, inertia=3.79e145, u_max=2.77e152, gamma=2.9e-122, dt=2.18e-180,
                      jerk_max=1.797e308), VALUE, "both"),
)

TRAJECTORY = Row(
    id="time_optimal_trajectory",
    core=_core.TimeOptimalTrajectory,
    reference=traj_reference,
    good=TRAJ_GOOD,
    invalid=TRAJ_INVALID,
    limits=lambda cfg: (min(0.0, cfg["distance"]), max(0.0, cfg["distance"])),
    run_plain=traj_run,
    run_plain_ref=traj_run_ref,
    method_args={"sample": (3,), "run": (4,)},
)

TRAJECTORY_JERK = Row(
    id="time_optimal_trajectory_jerk",
    core=_core.TimeOptimalTrajectory,
    reference=traj_reference,
    good=dict(TRAJ_GOOD, jerk_max=0.7),
    invalid=(),
    limits=TRAJECTORY.limits,
    run_plain=traj_run,
    run_plain_ref=traj_run_ref,
)


ROWS = (TRAJECTORY, TRAJECTORY_JERK)


def test_example_shows_what_it_says():
    """examples/03_time_optimal_trajectory.py (mirrored by its C++ twin, tests/test_examples.py): a monotone rest-to-rest move that starts at rest and ends short of 1 m by less than 1 %."""
    v = example_values("time_optimal_trajectory")
    assert all(np.diff(v["x"]) > 0)
    assert 0.99 < v["x"][-1] < 1.0
    assert v["v"][0] == 0.0
