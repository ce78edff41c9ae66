"""TimeOptimalTrajectory configuration fuzz: it has no run-time inputs, so its configuration is fuzzed instead.

Any mix of ordinary, huge, tiny and non-finite values either raises ValueError naming one of the invalid
parameters, or gives finite samples inside [0, D] that park exactly at (D, 0, 0, 0, 0). The run-time fault
semantics of the controllers with inputs are contract tests (test_contract.py), one table for all of them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from flexctl import _core
from flexctl import _testing as testing
from flexctl.reference import TimeOptimalTrajectory

NAN, INF = math.nan, math.inf


# -- TimeOptimalTrajectory: configuration fuzz ---------------------------------------------------------------------
SPECIALS = [0.0, -0.0, -1.0, NAN, INF, -INF, 1e200, -1e200, 1e-200, 5e-324]
values = st.one_of(st.floats(1e-3, 1e3), st.floats(-1e3, -1e-3), st.sampled_from(SPECIALS),
                   st.floats(-1e200, 1e200, allow_nan=False))


def invalid_parameters(kw: dict) -> set[str]:
    fin = math.isfinite
    bad = set()
    if not fin(kw["distance"]):
        bad.add("distance")
    for name in ("inertia", "u_max", "dt"):
        if not (fin(kw[name]) and kw[name] > 0.0):
            bad.add(name)
    if not (fin(kw["gamma"]) and kw["gamma"] >= 0.0):
        bad.add("gamma")
    if kw["jerk_max"] is not None and not (fin(kw["jerk_max"]) and kw["jerk_max"] > 0.0):
        bad.add("jerk_max")
    return bad


TRAJ_RUN = 2000  # steps per constructed example (>= 1e5 in total)


@settings(max_examples=80)
@given(distance=values, inertia=values, u_max=values, gamma=values, dt=values,
       jerk_max=st.one_of(st.none(), values))
def test_trajectory_config_fuzz_any(distance, inertia, u_max, gamma, dt, jerk_max):
    """Any mix of values: invalid ones raise ValueError naming one of the invalid parameters."""
    kw = dict(distance=distance, inertia=inertia, u_max=u_max, gamma=gamma, dt=dt, jerk_max=jerk_max)
    bad = invalid_parameters(kw)
    if bad:
        with pytest.raises(ValueError) as exc:
            _core.TimeOptimalTrajectory(**kw)
        assert str(exc.value).split(":")[0] in bad, str(exc.value)
    else:
        check_valid_trajectory(kw)


positive = st.one_of(st.floats(1e-3, 1e3), st.sampled_from([1e-200, 1e-100, 1e100, 1e200, 5e-324]),
                     st.floats(1e-200, 1e200))
signed = st.one_of(st.just(0.0), positive, positive.map(lambda v: -v))


@settings(max_examples=80)
@given(distance=signed, inertia=positive, u_max=positive, gamma=st.one_of(st.just(0.0), positive), dt=positive,
       jerk_max=st.one_of(st.none(), positive))
def test_trajectory_config_fuzz_valid(distance, inertia, u_max, gamma, dt, jerk_max):
    """Individually valid values (normal to huge/tiny): finite, bounded samples, parked exactly at D."""
    check_valid_trajectory(dict(distance=distance, inertia=inertia, u_max=u_max, gamma=gamma, dt=dt,
                                jerk_max=jerk_max))


def check_valid_trajectory(kw: dict) -> None:
    ref_kw = {k: v for k, v in kw.items() if k != "dt"}
    try:
        tr = _core.TimeOptimalTrajectory(**kw)
    except ValueError as exc:
        # individually valid, jointly out of floating-point range: u_max (the acceleration u_max / (gamma inertia)
        # is not a normal number) or distance (the plan cannot reproduce the move), the same in the twin
        fld = str(exc).split(":")[0]
        assert fld in ("u_max", "distance"), str(exc)
        with pytest.raises(ValueError, match=f"^{fld}:"):
            TimeOptimalTrajectory(**ref_kw)
        event("jointly out of range")
        return
    event("constructed")
    TimeOptimalTrajectory(**ref_kw)  # the twin accepts it too
    D, dt, jerk_max = kw["distance"], kw["dt"], kw["jerk_max"]
    T, ap = tr.duration, tr.peak_acceleration
    assert math.isfinite(T) and T >= 0.0
    rows = [tr.run(TRAJ_RUN)]
    assert tr.index == TRAJ_RUN
    k_end = math.ceil(T / dt) + 1 if T / dt < 2**50 else None  # k_end * dt >= T exactly in floating point
    ks = [0, 1, TRAJ_RUN, 2**40, 2**62]
    if k_end is not None:
        ks += [k_end // 2, k_end // 3, max(k_end - 1, 0), k_end, k_end + 1]
        ks += [int(k) for k in testing.rng(0).integers(0, k_end + 1, size=200)]
    rows.append(tr.sample(np.array(ks, dtype=np.int64)))
    S = np.concatenate(rows)
    assert np.all(np.isfinite(S))
    tol = 1.0 + 1e-9
    assert np.all(np.abs(S[:, 0]) <= abs(D) * tol)
    assert np.all(S[:, 0] * np.copysign(1.0, D) >= 0.0)  # never behind the start
    if math.isfinite(ap):
        assert np.all(np.abs(S[:, 2]) <= ap * tol)
    if jerk_max is not None:
        assert np.all(np.abs(S[:, 3]) <= jerk_max * tol)
    assert np.all(S[:, 4] == 0.0)
    if k_end is not None:  # parked at the end: exactly (D, 0, 0, 0, 0)
        np.testing.assert_array_equal(tr.sample(np.array([k_end, k_end + 1, 2**62])),
                                      np.tile([D, 0.0, 0.0, 0.0, 0.0], (3, 1)))
