"""flexctl._core.MirrorDescentIsm from Python: argument errors naming the parameter, faults (NaN/Inf bursts,
huge values against the storable bound), options (loss, eps, boundary, limits, n), and core == reference over
long random runs inside and outside the admissible ball (Nazin, Alazki & Poznyak 2023, sec. 4, eq. 17-19)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from contract import INF, MAX, NAN, SHAPE, VALUE, Row, example_values, rel_err
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _core, reference
from flexctl import _testing as testing
from flexctl._contract import largest_power_of_two_at_most
from flexctl.reference import MirrorDescentIsm as Reference

Core = _core.MirrorDescentIsm
GOOD = dict(dt=1e-3, radius=0.6, theta=0.1, c0=0.8, c1=0.1, c2=0.2, rho=0.2)


def zeros(n=3):
    return [np.zeros(n) for _ in range(5)]


# -- argument errors -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("i,name", list(enumerate(["x1", "x2", "x1_ref", "x2_ref", "x2_ref_dot"])))
def test_step_errors_name_the_argument(i, name):
    c = Core(**GOOD)
    args = zeros()
    args[i] = np.zeros(2)
    with pytest.raises(ValueError, match=rf"^{name}: expected shape \(3,\)"):
        c.step(*args)
    for bad in ("0.1", None, [1j, 0, 0], True):
        args[i] = bad
        with pytest.raises(TypeError, match=rf"^{name}:"):
            c.step(*args)
    assert c.k == 0 and c.fault_count == 0  # nothing ran


@pytest.mark.parametrize("i,name", list(enumerate(["X1", "X2", "X1R", "X2R", "X2RD"])))
def test_run_errors_name_the_argument(i, name):
    c = Core(**GOOD)
    args = [np.zeros((4, 3)) for _ in range(5)]
    args[i] = np.zeros((5, 3)) if i else np.zeros((4, 2))
    with pytest.raises(ValueError, match=rf"^{name}: expected shape"):
        c.run(*args)
    args[i] = "x"
    with pytest.raises(TypeError, match=rf"^{name}:"):
        c.run(*args)


@pytest.mark.parametrize("field", ["dt", "radius", "theta", "c0", "c1", "c2", "rho", "eps", "boundary", "u_min", "u_max"])
def test_config_fields_type_errors_name_the_field(field):
    cfg = Core.Config(**GOOD)
    with pytest.raises(TypeError, match=rf"^{field}:"):
        setattr(cfg, field, "1.0")
    with pytest.raises(TypeError, match=rf"^{field}:"):
        Core(**dict(GOOD, **{field: None}))


def test_loss_and_n_are_checked_on_assignment():
    cfg = Core.Config(**GOOD)
    with pytest.raises(ValueError, match=r"^loss: must be 'l1' or 'eps'"):
        cfg.loss = "huber"
    with pytest.raises(TypeError, match=r"^loss:"):
        cfg.loss = 1
    for bad in (0, 4, -1):
        with pytest.raises(ValueError, match=r"^n:"):
            cfg.n = bad
    with pytest.raises(TypeError, match=r"^n:"):
        cfg.n = 2.0
    cfg.loss, cfg.n = "eps", 2
    assert (cfg.loss, cfg.n) == ("eps", 2)


def test_validate_and_configure_report_the_field():
    res = Core.validate(Core.Config(**dict(GOOD, theta=-1.0)))
    assert not res and res.field == "theta" and res.status == _core.Status.OutOfRange
    res = Core.validate(Core.Config(**dict(GOOD, u_min=1.0, u_max=1.0)))
    assert res.field == "u_min" and res.status == _core.Status.NotOrdered  # an equal pair blames its min side
    res = Core.validate(Core.Config(**dict(GOOD, u_max=INF)))
    assert res.field == "u_max" and res.status == _core.Status.NotFinite  # "no limit" is -MAX, MAX
    for cfg in (Core.Config(), Core.Config(**GOOD), Core(**GOOD).config):  # the same default by every road
        assert (cfg.u_min, cfg.u_max) == (-MAX, MAX)
    assert Core.validate(Core.Config(**GOOD))
    c = Core(**GOOD, n=2)
    with pytest.raises(ValueError, match=r"^radius: out of range"):
        c.configure(Core.Config(**dict(GOOD, radius=0.0, n=3)))
    assert c.n == 2 and c.config.radius == GOOD["radius"]  # old config (and size) kept
    c.configure(Core.Config(**dict(GOOD, n=1)))
    assert c.n == 1 and c.step(*zeros(1)).shape == (1,)


def test_safe_before_init():
    obj = Core.__new__(Core)
    for call in (lambda: obj.step(*zeros()), lambda: obj.s, lambda: obj.initial_status, lambda: obj.reset(),
                 lambda: obj.run(*[np.zeros((2, 3))] * 5), lambda: obj.config, lambda: obj.loss):
        with pytest.raises(TypeError, match="__init__"):
            call()
    cfg = Core.Config.__new__(Core.Config)
    with pytest.raises(TypeError, match="__init__"):
        cfg.theta = 1.0


# -- the law at the first step ---------------------------------------------------------------------------------------
def test_first_step_inside_the_ball_starts_on_the_surface():
    c = Core(**GOOD)
    d1, d2 = np.array([0.1, -0.2, 0.05]), np.array([0.3, 0.1, -0.4])  # eta = 0.1 d2 + d1: norm 0.24 < 0.6
    x2rd = np.array([0.2, 0.0, -0.1])
    u = c.step(d1, d2, np.zeros(3), np.zeros(3), x2rd)
    assert np.all(c.s == 0.0) and c.initial_status == _core.Status.Ok
    np.testing.assert_allclose(c.eta, 0.1 * d2 + d1, rtol=1e-15)
    # Sign(0) = 0: u = -2 d2 / theta + x2_ref' - sign(d1) / theta
    np.testing.assert_allclose(u, -2 * d2 / 0.1 + x2rd - np.sign(d1) / 0.1, rtol=1e-14)
    assert c.k == 1 and c.t == pytest.approx(1e-3) and np.array_equal(c.zeta, 1e-3 * np.sign(d1))


def test_first_step_outside_the_ball_reports_radius_and_still_runs():
    c = Core(**dict(GOOD, radius=0.1), n=2)
    c.step(np.array([0.3, 0.4]), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
    assert c.initial_status == _core.Status.OutOfRange and not c.fault
    np.testing.assert_allclose(c.s, np.array([0.3, 0.4]) * (1 - 0.1 / 0.5), rtol=1e-14)  # eta - P(eta)
    c.reset()
    assert c.initial_status == _core.Status.Ok and c.k == 0 and np.all(c.zeta == 0)


def test_eps_loss_has_a_dead_zone_and_the_boundary_layer_is_linear():
    c = Core(**dict(GOOD, c1=0.0, c2=0.0), loss="eps", eps=0.2, boundary=0.5, n=2)
    assert c.loss == "eps"
    x = [np.array([0.15, -0.25]), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)]
    c.step(*x)
    assert np.array_equal(c.zeta, [0.0, -1e-3])  # |0.15| <= eps: no subgradient
    # second step inside the ball: s = dt d2 + d1 - (eta - zeta) = zeta (d2 = 0): Sign = zeta / 0.5, k_t = 1
    u = c.step(*x)
    ha = np.array([0.0, -1.0])  # H = I inside
    np.testing.assert_allclose(u, -ha / (1e-3 + 0.1) - 1.0 * (np.array([0.0, -1e-3]) / 0.5), rtol=1e-12)
    exact = Core(**dict(GOOD, c1=0.0, c2=0.0), loss="eps", eps=0.2, n=2)
    exact.step(*x)
    ue = exact.step(*x)
    assert ue[1] == pytest.approx(1.0 / 0.101 + 1.0, rel=1e-12)  # exact Sign(-1e-3) = -1, u = -Ha/tau + k_t


def test_limits_clamp_every_axis():
    c = Core(**GOOD, u_min=-0.5, u_max=0.25)
    gen = testing.rng(4)
    U = c.run(*[gen.normal(size=(2000, 3)) for _ in range(5)])
    assert U.min() >= -0.5 and U.max() <= 0.25 and np.any(U == -0.5) and np.any(U == 0.25)
    rest = Core(**GOOD, u_min=0.1, u_max=0.25)
    bad = zeros()
    bad[0] = np.array([np.nan, 0.0, 0.0])
    assert np.array_equal(rest.step(*bad), np.full(3, 0.1))  # held before the first good step: clamp(0)


# -- faults ----------------------------------------------------------------------------------------------------------
def test_input_bound_is_the_documented_formula():
    for over in ({}, dict(theta=5.0), dict(theta=1e-4, c1=1e10), dict(c2=1e300), dict(theta=1e300)):
        for n in (1, 2, 3):
            cfg = dict(GOOD, **over, n=n)
            assert Core(**cfg).input_bound == mdism_input_bound(cfg)
    assert Core(**GOOD).input_bound >= 1e150


def test_bursts_hold_and_resume():
    gen = testing.rng(7)
    t = 3000
    inp = [0.2 * gen.normal(size=(t, 3)) for _ in range(5)]
    bad = np.zeros(t, bool)
    bad[100:140] = bad[500] = bad[2000:2003] = True
    for i in np.flatnonzero(bad):
        inp[int(gen.integers(0, 5))][i, int(gen.integers(0, 3))] = gen.choice([np.nan, np.inf, -np.inf])
    c = Core(**GOOD)
    ref = Core(**GOOD)
    ks, zetas = [], []
    for i in range(t):
        u = c.step(*[a[i] for a in inp])
        assert np.all(np.isfinite(u)) and c.fault == bad[i]
        ks.append(c.k)
        zetas.append(c.zeta)
    assert c.fault_count == bad.sum() and c.k == t - bad.sum()
    ks = np.array(ks)
    assert np.all(np.diff(ks)[bad[1:]] == 0)  # k does not advance on a fault
    assert all(np.array_equal(zetas[i], zetas[i - 1]) for i in np.flatnonzero(bad) if i)
    # the good steps alone give the same outputs: a fault leaves no trace
    good = [a[~bad] for a in inp]
    np.testing.assert_array_equal(ref.run(*good)[-1], c.u)


def test_huge_values_fault_only_above_the_bound():
    c = Core(**GOOD)
    X = c.input_bound
    x = zeros()
    x[3] = np.array([0.0, X, 0.0])
    c.step(*x)
    assert not c.fault
    x[3] = np.array([0.0, np.nextafter(X, np.inf), 0.0])
    c.step(*x)
    assert c.fault and c.k == 1
    for v in (1.7e308, -1e200, X * 2):
        x[4] = np.array([v, 0.0, 0.0])
        c.step(*x)
        assert c.fault
    for _ in range(100):  # moderate after huge: finite and never a fault
        u = c.step(*[np.full(3, 1e150)] * 2 + [np.zeros(3)] * 3)
        assert not c.fault and np.all(np.isfinite(u)) and np.all(np.isfinite(c.s))


def test_run_is_bitwise_the_step_loop():
    gen = testing.rng(9)
    inp = [gen.normal(size=(4000, 2)) for _ in range(5)]
    inp[1][77, 0] = np.nan
    a, b = Core(**GOOD, n=2, boundary=0.05), Core(**GOOD, n=2, boundary=0.05)
    U = a.run(*inp)
    V = np.array([b.step(*[x[i] for x in inp]) for i in range(4000)])
    assert U.tobytes() == V.tobytes() and a.fault_count == b.fault_count == 1
    assert np.array_equal(a.zeta, b.zeta) and np.array_equal(a.s, b.s) and a.k == b.k


# -- core == reference -----------------------------------------------------------------------------------------------
@pytest.mark.slow  # long core == reference runs (the contract's short runs keep core == reference in the fast tier)
@settings(max_examples=5)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([1, 2, 3]), loss=st.sampled_from(["l1", "eps"]),
       boundary=st.sampled_from([0.0, 0.05]), start=st.sampled_from([0.01, 2.0]),
       limits=st.sampled_from([(-MAX, MAX), (-3.0, 2.0)]))
def test_core_equals_reference_over_long_runs(seed, n, loss, boundary, start, limits):
    """10_000 steps per example, w = eta - zeta crossing the ball's sphere, with a few faults."""
    gen = testing.rng(seed)
    t = 10_000
    cfg = dict(dt=0.005, radius=float(gen.uniform(0.2, 1.0)), theta=float(gen.uniform(0.05, 1.0)),
               c0=float(gen.uniform(0, 1)), c1=float(gen.uniform(0, 0.5)), c2=float(gen.uniform(0, 0.5)),
               rho=float(gen.uniform(0, 0.3)), loss=loss, eps=0.05 if loss == "eps" else 0.0, boundary=boundary,
               u_min=limits[0], u_max=limits[1], n=n)
    walk = lambda s: np.cumsum(s * gen.normal(size=(t, n)), axis=0)  # noqa: E731
    x1r, x2r, x2rd = walk(0.01), walk(0.01), 0.5 * gen.normal(size=(t, n))
    ramp = np.minimum(1.0, np.arange(t)[:, None] / 50)  # the bias grows in: inside the ball at first when start is small
    d1 = start * gen.normal(size=n) + gen.uniform(-0.3, 0.3, n) * ramp + walk(0.01)
    d2 = start * gen.normal(size=n) + walk(0.02)
    inp = [x1r + d1, x2r + d2, x1r, x2r, x2rd]
    inp[int(gen.integers(0, 5))][int(gen.integers(0, t)), 0] = np.nan
    core, ref = Core(**cfg), Reference(**cfg)
    U = core.run(*inp)
    outside = 0
    V = np.empty_like(U)
    for i in range(t):
        V[i] = ref.step(*[a[i] for a in inp])
        outside += np.linalg.norm(np.asarray(ref.eta) - np.asarray(ref.zeta)) > cfg["radius"]
    assert rel_err(U, V) <= 1e-12
    assert rel_err(core.s, ref.s) <= 1e-12 and rel_err(core.zeta, ref.zeta) <= 1e-12
    assert core.fault_count == ref.fault_count == 1 and core.k == ref.k
    assert str(core.initial_status).split(".")[-1] == str(ref.initial_status).split(".")[-1]
    assert outside > 0  # the projection and the Hessian of eq. 20, 23 were exercised
    if start < 0.1:  # starting inside: ||eta|| <= r, s(0) = 0, and the inside of the ball was visited too
        assert str(core.initial_status).endswith("Ok") and outside < t


def test_config_repr_pastes_back_with_n():
    cfg = Core.Config(**GOOD, loss="eps", eps=0.01, u_max=2.0, n=2)
    back = eval(repr(cfg), {"MirrorDescentIsm": Core})  # noqa: S307 (every field finite: no name "inf" needed)
    assert repr(back) == repr(cfg) and back.n == 2 and back.loss == "eps" and back.u_max == 2.0
    assert Core.validate(back) and Core(**{k: getattr(back, k) for k in (*GOOD, "n")}).n == 2


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
# Storable input bound (the header mirror_descent_ism.hpp and the reference use the same definition): with
# MAX = sys.float_info.max and P2 the largest power of two <= q,
#   input_bound = min(P2(sqrt(MAX) / ((4 n) (1 + theta))), P2(MAX / (2 ((4 / theta + 1) + n (c1 + c2)))));
# a step faults when an input component is NaN or above it in magnitude, or when s or the unclamped u is not finite.
def mdism_input_bound(cfg: dict) -> float:
    p2 = largest_power_of_two_at_most
    n, theta = cfg.get("n", 3), cfg["theta"]
    quad = p2(math.sqrt(sys.float_info.max) / ((4.0 * n) * (1.0 + theta)))
    lin = p2(sys.float_info.max / (2.0 * ((4.0 / theta + 1.0) + n * (cfg["c1"] + cfg["c2"]))))
    return min(quad, lin)


def mdism_good(n: int, **over) -> dict:
    return dict(dict(dt=0.01, radius=0.5, theta=0.2, c0=0.5, c1=0.2, c2=0.1, rho=0.1, loss="l1", eps=0.0,
                     boundary=0.0, u_min=-5.0, u_max=5.0, n=n), **over)


def mdism_inputs(n: int, start: float):
    """Reference random walks; errors d1 with a persistent bias per axis (so zeta drifts and w = eta - zeta
    leaves the ball of radius 0.5 within ~50 steps) and initial errors of size `start` (inside or outside)."""
    def gen_inputs(gen, t):
        walk = lambda s: np.cumsum(s * gen.normal(size=(t, n)), axis=0)
        x1r, x2r, x2rd = walk(0.01), walk(0.01), 0.3 * gen.normal(size=(t, n))
        d1 = start * gen.normal(size=n) + gen.uniform(-0.3, 0.3, n) * np.minimum(1.0, np.arange(t)[:, None] / 20) + walk(0.01)
        d2 = start * gen.normal(size=n) + walk(0.02)
        return [x1r + d1, x2r + d2, x1r, x2r, x2rd]
    return gen_inputs


def mdism_poison(gen, inp, i, v):
    inp[int(gen.integers(0, 5))][i, int(gen.integers(0, inp[0].shape[1]))] = v


def mdism_invalid(n: int) -> tuple:
    return (
        ("dt", dict(dt=0.0), VALUE, "both"),
        ("dt", dict(dt=-1e-3), VALUE, "both"),
        ("dt", dict(dt=NAN), VALUE, "both"),
        ("dt", dict(dt=INF), VALUE, "both"),
        ("dt", dict(dt=5e-324), VALUE, "both"),  # 1/dt overflows
        ("radius", dict(radius=0.0), VALUE, "both"),
        ("radius", dict(radius=-1.0), VALUE, "both"),
        ("radius", dict(radius=NAN), VALUE, "both"),
        ("radius", dict(radius=INF), VALUE, "both"),
        ("theta", dict(theta=0.0), VALUE, "both"),
        ("theta", dict(theta=NAN), VALUE, "both"),
        ("theta", dict(theta=INF), VALUE, "both"),
        ("c0", dict(c0=-1.0), VALUE, "both"),
        ("c0", dict(c0=NAN), VALUE, "both"),
        ("c1", dict(c1=INF), VALUE, "both"),
        ("c2", dict(c2=-1e-300), VALUE, "both"),
        ("rho", dict(rho=NAN), VALUE, "both"),
        ("rho", dict(rho=-0.5), VALUE, "both"),
        ("loss", dict(loss="l2"), SHAPE, "both"),
        ("eps", dict(eps=-0.1), VALUE, "both"),
        ("eps", dict(eps=INF), VALUE, "both"),
        ("boundary", dict(boundary=-1.0), VALUE, "both"),
        ("boundary", dict(boundary=NAN), VALUE, "both"),
        ("u_min", dict(u_min=1.0, u_max=1.0), VALUE, "both"),
        ("u_min", dict(u_min=2.0, u_max=-2.0), VALUE, "both"),
        ("u_min", dict(u_min=NAN), VALUE, "both"),
        ("u_max", dict(u_max=NAN), VALUE, "both"),
        ("u_min", dict(u_min=INF, u_max=INF), VALUE, "both"),
        ("n", dict(n=0), SHAPE, "core"),
        ("n", dict(n=4), SHAPE, "core"),  # the binding instantiates n = 1..3
    )


def mdism_row(id: str, n: int, start: float, **over) -> Row:
    good = mdism_good(n, **over)
    zeros = tuple(np.zeros(n) for _ in range(5))
    return Row(
        id=id,
        core=_core.MirrorDescentIsm,
        reference=reference.MirrorDescentIsm,
        good=good,
        invalid=mdism_invalid(n) if n == 3 else (),
        limits=lambda cfg: (cfg["u_min"], cfg["u_max"]),
        inputs=mdism_inputs(n, start),
        args=lambda inp, i: tuple(a[i] for a in inp),
        batch=lambda inp: tuple(inp),
        poison=mdism_poison,
        method_args={"step": zeros, "run": tuple(np.zeros((2, n)) for _ in range(5))},
    )


ROWS = (
    mdism_row("mirror_descent_ism_3", 3, 0.02),  # l1, exact Sign, starts inside the ball
    mdism_row("mirror_descent_ism_2_eps", 2, 1.0, loss="eps", eps=0.05, boundary=0.1, u_min=-MAX, u_max=MAX),  # outside
    mdism_row("mirror_descent_ism_1", 1, 0.3, u_min=-2.0, u_max=3.0),
)


def test_example_shows_what_it_says():
    """examples/04_mirror_descent_ism.py (mirrored by its C++ twin, tests/test_examples.py): both joints within 5 mrad under the unknown load."""
    v = example_values("mirror_descent_ism")
    assert max(abs(v["final_error0"][0]), abs(v["final_error1"][0])) < 5e-3
