"""Fault safety of the C++ controllers under fuzzed inputs, and every invalid-configuration class.

Inputs mix ordinary values, huge finite values (|x| up to 1e200, far from DBL_MAX so that no sum in a
controller can overflow), NaN and +/-Inf in every input. Properties (flexctl._core, batch run() for volume,
step() on a subsample for the fault flag):

* the output is always finite and inside the configured limits;
* at a step with a non-finite input the output equals the previous output and ``fault`` is set;
* a step whose inputs are all finite is not a fault (the fault clears and the controller resumes).

TimeOptimalTrajectory has no run-time inputs: its configuration is fuzzed instead.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from test_smcpe import GOOD as SMCPE_GOOD
from test_smcpe import SHAPES, random_config
from test_trajectory import BAD as TRAJECTORY_BAD

from flexctl import _core, reference, testing
from flexctl.trajectory import TimeOptimal

NAN, INF = math.nan, math.inf
HUGE_EXP = 200.0  # huge values are 10**U(0, 200)


def poison(gen: np.random.Generator, a: np.ndarray, p_huge: float) -> None:
    """Replace entries of ``a`` by huge finite values (either sign) with probability p_huge, in place."""
    idx = gen.random(a.shape) < p_huge
    k = int(idx.sum())
    a[idx] = gen.choice([-1.0, 1.0], size=k) * 10.0 ** gen.uniform(0.0, HUGE_EXP, size=k)


def bad_steps(gen: np.random.Generator, t: int, p_bad: float, forced=(0, 5, 6, 7, 50, 51, 120)) -> np.ndarray:
    """Steps that get a non-finite input: random ones, bursts, and a few fixed ones in the step() subsample."""
    bad = gen.random(t) < p_bad
    for start in gen.integers(0, t, size=3):  # bursts
        bad[start:start + int(gen.integers(1, 40))] = True
    bad[list(forced)] = True
    bad[-1] = False
    return bad


def nonfinite(gen: np.random.Generator, k: int) -> np.ndarray:
    return gen.choice([NAN, INF, -INF], size=k)


# -- ImpulseShaper -------------------------------------------------------------------------------------------------
SHAPER_T = 10_000  # x 20 examples = 2e5 steps
SUBSAMPLE = 300


@settings(max_examples=20)
@given(seed=st.integers(0, 2**32 - 1), p_huge=st.sampled_from([0.0, 0.01, 0.2]),
       p_bad=st.sampled_from([0.002, 0.05, 0.3]), rounding=st.sampled_from(["split", "nearest"]))
def test_shaper_fuzz_output_finite_bounded_and_held(seed, p_huge, p_bad, rounding):
    gen = testing.rng(seed)
    shaper = testing.random_shaper(gen, dt=1e-3)
    lo = float(gen.uniform(-3.0, 1.0))
    hi = lo + float(gen.uniform(0.1, 4.0))
    x = 3.0 * testing.random_signal(gen, SHAPER_T)
    poison(gen, x, p_huge)
    bad = bad_steps(gen, SHAPER_T, p_bad)
    x[bad] = nonfinite(gen, int(bad.sum()))

    y = _core.ImpulseShaper(shaper, 1e-3, rounding=rounding, y_min=lo, y_max=hi).run(x)
    assert np.all(np.isfinite(y))
    assert np.all((y >= lo) & (y <= hi))
    prev = np.concatenate([[min(max(0.0, lo), hi)], y[:-1]])  # reset(0) output, then the last output
    np.testing.assert_array_equal(y[bad], prev[bad])

    sh = _core.ImpulseShaper(shaper, 1e-3, rounding=rounding, y_min=lo, y_max=hi)
    last, faults = prev[0], 0
    for i in range(SUBSAMPLE):
        out = sh.step(x[i])
        assert out == y[i]  # step() and run() are the same state machine
        faults += int(bad[i])
        assert sh.fault == bad[i]  # set on a non-finite input, cleared by the next finite one
        assert sh.fault_count == faults
        if bad[i]:
            assert out == last
        last = out


# -- Smcpe ---------------------------------------------------------------------------------------------------------
SMCPE_T = 8000  # x 25 examples = 2e5 steps


def smcpe_stream(gen, t, m, n, p_huge, p_bad):
    X = np.cumsum(0.01 * gen.normal(size=(t, m, n)), axis=0)
    XD = np.cumsum(0.01 * gen.normal(size=(t, m, n + 1)), axis=0)
    poison(gen, X, p_huge)
    poison(gen, XD, p_huge)
    bad = bad_steps(gen, t, p_bad)
    for i in np.flatnonzero(bad):  # 1..3 poisoned entries anywhere in x or xd
        for _ in range(int(gen.integers(1, 4))):
            arr = X if gen.random() < 0.5 else XD
            j, c = int(gen.integers(0, m)), int(gen.integers(0, arr.shape[2]))
            arr[i, j, c] = gen.choice([NAN, INF, -INF])
    return X, XD, bad


@settings(max_examples=25)
@given(seed=st.integers(0, 2**32 - 1), shape=st.sampled_from(SHAPES), p_huge=st.sampled_from([0.0, 0.01, 0.1]),
       p_bad=st.sampled_from([0.002, 0.05, 0.3]))
def test_smcpe_fuzz_output_finite_bounded_and_held(seed, shape, p_huge, p_bad):
    m, n = shape
    gen = testing.rng(seed)
    cfg = random_config(gen, m, n)
    X, XD, bad = smcpe_stream(gen, SMCPE_T, m, n, p_huge, p_bad)
    assert np.array_equal(bad, ~(np.isfinite(X).all(axis=(1, 2)) & np.isfinite(XD).all(axis=(1, 2))))

    U = _core.Smcpe(**cfg).run(X, XD)
    assert U.shape == (SMCPE_T, m)
    assert np.all(np.isfinite(U))
    assert np.all((U >= cfg["u_min"]) & (U <= cfg["u_max"]))
    prev = np.concatenate([np.zeros((1, m)), U[:-1]])  # u = 0 after reset, then the last applied input
    np.testing.assert_array_equal(U[bad], prev[bad])

    c = _core.Smcpe(**cfg)
    last, faults = np.zeros(m), 0
    for i in range(SUBSAMPLE):
        out = c.step(X[i], XD[i])
        np.testing.assert_array_equal(out, U[i])
        faults += int(bad[i])
        # huge finite inputs are not faults: nothing overflows below 1e200 (only non-finite inputs fault)
        assert c.fault == bad[i]
        assert c.fault_count == faults
        if bad[i]:
            np.testing.assert_array_equal(out, last)
        last = out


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
        # individually valid, jointly out of floating-point range: the combined name, same as the reference
        assert str(exc).startswith("distance/inertia/u_max/gamma:"), str(exc)
        with pytest.raises(ValueError, match="^distance/inertia/u_max/gamma:"):
            TimeOptimal(**ref_kw)
        event("jointly out of range")
        return
    event("constructed")
    TimeOptimal(**ref_kw)  # the reference accepts it too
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
    if math.isfinite(ap):
        assert np.all(np.abs(S[:, 2]) <= ap * tol)
    if jerk_max is not None:
        assert np.all(np.abs(S[:, 3]) <= jerk_max * tol)
    assert np.all(S[:, 4] == 0.0)
    if k_end is not None:  # parked at the end: exactly (D, 0, 0, 0, 0)
        np.testing.assert_array_equal(tr.sample(np.array([k_end, k_end + 1, 2**62])),
                                      np.tile([D, 0.0, 0.0, 0.0, 0.0], (3, 1)))


# -- every invalid configuration class, core and reference ----------------------------------------------------------
SHAPER_GOOD = dict(amplitudes=[1.0, 1.0], times=[0.0, 0.1], dt=1e-3)
TRAJ_GOOD = dict(distance=1.0, inertia=1.0, u_max=1.0, gamma=1.0, jerk_max=None)
BOTH, CORE = "both", "core"

# (controller, which implementations, parameter the message must start with, overrides of the good config)
INVALID = [
    # ImpulseShaper: Status::InvalidDt, InvalidCount, InvalidAmplitudes, InvalidTimes, TooLong, InvalidLimits, rounding
    ("shaper", BOTH, "dt", dict(dt=0.0)),
    ("shaper", BOTH, "dt", dict(dt=-1e-3)),
    ("shaper", BOTH, "dt", dict(dt=NAN)),
    ("shaper", BOTH, "dt", dict(dt=INF)),
    ("shaper", BOTH, "amplitudes", dict(amplitudes=[], times=[])),
    ("shaper", CORE, "amplitudes", dict(amplitudes=np.ones(129), times=np.zeros(129))),  # > 128 impulses
    ("shaper", BOTH, "amplitudes", dict(amplitudes=[1.0, NAN])),
    ("shaper", BOTH, "amplitudes", dict(amplitudes=[INF, 1.0])),
    ("shaper", BOTH, "amplitudes", dict(amplitudes=[1.0, -1.0])),  # zero sum
    ("shaper", BOTH, "amplitudes", dict(amplitudes=[1e308, 1e308])),  # sum overflows
    ("shaper", BOTH, "times", dict(times=[0.0, -0.1])),
    ("shaper", BOTH, "times", dict(times=[0.1, 0.0])),  # descending
    ("shaper", BOTH, "times", dict(times=[0.0, NAN])),
    ("shaper", BOTH, "times", dict(times=[0.0, INF])),
    ("shaper", BOTH, "times", dict(times=[0.0])),  # length mismatch
    ("shaper", BOTH, "times", dict(times=[0.0, 100.0])),  # TooLong: 1e5 samples > 65535
    ("shaper", BOTH, "y_min", dict(y_min=1.0, y_max=0.0)),
    ("shaper", BOTH, "y_min", dict(y_min=0.5, y_max=0.5)),
    ("shaper", BOTH, "y_min", dict(y_min=NAN, y_max=1.0)),
    ("shaper", BOTH, "y_min", dict(y_min=-1.0, y_max=NAN)),
    ("shaper", BOTH, "rounding", dict(rounding="floor")),
    # Smcpe: InvalidDt, InvalidSurface, InvalidGainP, InvalidGain, InvalidBoundaryLayer, SingularInputMatrix,
    # InvalidLimits, and the shape checks
    ("smcpe", BOTH, "dt", dict(dt=0.0)),
    ("smcpe", BOTH, "dt", dict(dt=-1e-3)),
    ("smcpe", BOTH, "dt", dict(dt=NAN)),
    ("smcpe", BOTH, "dt", dict(dt=INF)),
    ("smcpe", BOTH, "surface", dict(surface=[1.0, -3.0, 3.0])),
    ("smcpe", BOTH, "surface", dict(surface=[10.0, 1.0, 1.0])),  # positive but not Hurwitz (Routh)
    ("smcpe", BOTH, "surface", dict(surface=[0.0, 3.0, 3.0])),
    ("smcpe", BOTH, "surface", dict(surface=[1.0, NAN, 3.0])),
    ("smcpe", BOTH, "surface", dict(surface=[1.0, INF, 3.0])),
    ("smcpe", BOTH, "surface", dict(surface=[[1.0, 3.0, 3.0], [1.0, 3.0, 3.0]])),  # 2 rows for M = 1
    ("smcpe", CORE, "surface", dict(surface=[1.0, 4.0, 6.0, 4.0])),  # N = 5 > 4
    ("smcpe", BOTH, "P", dict(P=-1.0)),
    ("smcpe", BOTH, "P", dict(P=INF)),
    ("smcpe", BOTH, "P", dict(P=NAN)),
    ("smcpe", BOTH, "P", dict(P=[1.0, 2.0])),
    ("smcpe", BOTH, "k", dict(k=-0.1)),
    ("smcpe", BOTH, "k", dict(k=NAN)),
    ("smcpe", BOTH, "k", dict(k=[1.0, 2.0])),
    ("smcpe", BOTH, "eps", dict(eps=0.0)),
    ("smcpe", BOTH, "eps", dict(eps=-1.0)),
    ("smcpe", BOTH, "eps", dict(eps=INF)),
    ("smcpe", BOTH, "eps", dict(eps=NAN)),
    ("smcpe", BOTH, "B", dict(B=0.0)),
    ("smcpe", BOTH, "B", dict(B=NAN)),
    ("smcpe", BOTH, "B", dict(B=INF)),
    ("smcpe", BOTH, "B", dict(B=[[1.0, 2.0], [2.0, 4.0]])),  # singular
    ("smcpe", BOTH, "B", dict(B=[[1.0, 1.0], [1.0, 1.0 + 1e-15]])),  # ill-conditioned
    ("smcpe", BOTH, "B", dict(B=[[1.0, 2.0, 3.0]])),  # not square
    ("smcpe", CORE, "B", dict(B=np.eye(4))),  # M = 4 > 3
    ("smcpe", BOTH, "u_min", dict(u_min=1.0)),  # u_min == u_max
    ("smcpe", BOTH, "u_min", dict(u_min=2.0)),
    ("smcpe", BOTH, "u_min|u_max", dict(u_max=NAN)),
    ("smcpe", BOTH, "u_min|u_max", dict(u_max=INF)),
    ("smcpe", BOTH, "u_min|u_max", dict(u_min=-INF)),
    # TimeOptimalTrajectory: InvalidDistance, InvalidInertia, InvalidInputBound, InvalidGamma, InvalidJerk,
    # InvalidDt (core only: the reference has no dt), InvalidTrajectory (the table of test_trajectory.py, plus more)
    *[("trajectory", BOTH, name, bad) for name, bad in TRAJECTORY_BAD],
    ("trajectory", BOTH, "distance", dict(distance=-INF)),
    ("trajectory", BOTH, "inertia", dict(inertia=NAN)),
    ("trajectory", BOTH, "u_max", dict(u_max=-1.0)),
    ("trajectory", BOTH, "u_max", dict(u_max=INF)),
    ("trajectory", BOTH, "gamma", dict(gamma=NAN)),
    ("trajectory", BOTH, "jerk_max", dict(jerk_max=INF)),
    ("trajectory", CORE, "dt", dict(dt=0.0)),
    ("trajectory", CORE, "dt", dict(dt=-1e-3)),
    ("trajectory", CORE, "dt", dict(dt=NAN)),
    ("trajectory", CORE, "dt", dict(dt=INF)),
    ("trajectory", BOTH, "distance/inertia/u_max/gamma", dict(u_max=1e-300, inertia=1e300)),  # a underflows
]

IMPLS = {
    "shaper": (_core.ImpulseShaper, reference.ImpulseShaper, SHAPER_GOOD),
    "smcpe": (_core.Smcpe, reference.Smcpe, SMCPE_GOOD),
    "trajectory": (_core.TimeOptimalTrajectory, TimeOptimal, TRAJ_GOOD),
}


def _cases():
    for i, (ctl, which, param, over) in enumerate(INVALID):
        core, ref, _ = IMPLS[ctl]
        impls = [("core", core)] + ([("reference", ref)] if which == BOTH else [])
        for label, impl in impls:
            yield pytest.param(ctl, impl, param, over, id=f"{ctl}-{label}-{param}-{i}")


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the reference summing 1e308 + 1e308
@pytest.mark.parametrize("ctl,impl,param,over", list(_cases()))
def test_every_invalid_configuration_names_its_parameter(ctl, impl, param, over):
    kw = dict(IMPLS[ctl][2], **over)
    if ctl == "smcpe" and np.ndim(kw["B"]) == 2 and np.shape(kw["B"])[0] == np.shape(kw["B"])[1] == 2:
        kw["surface"] = [[1.0, 3.0, 3.0]] * 2  # a 2x2 B makes M = 2
    with pytest.raises(ValueError, match=rf"^(?:{param})"):
        impl(**kw)


def test_invalid_table_covers_every_status():
    """Each Status of the three controllers (and the binding-level checks) has a row above."""
    seen = {(ctl, param) for ctl, _, param, _ in INVALID}
    want = {("shaper", p) for p in ("dt", "amplitudes", "times", "y_min", "rounding")}
    want |= {("smcpe", p) for p in ("dt", "surface", "P", "k", "eps", "B", "u_min")}
    want |= {("trajectory", p) for p in ("distance", "inertia", "u_max", "gamma", "jerk_max", "dt",
                                          "distance/inertia/u_max/gamma")}
    assert want <= seen
