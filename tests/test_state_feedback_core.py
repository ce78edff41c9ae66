"""flexctl._core.StateFeedback from Python: the shapes read from the arrays (1-D vectors, every size the binding
instantiates, against the reference), the closed loop of Xu & Meckl's Fig. 8 on a model that matches (the plant
follows the nominal state exactly; the observer error is (A - L C)^k e0 in closed form, with place_poles gains),
the observer seeing the clamped input, argument errors naming the parameter, reset(x0), faults and Config."""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np
import pytest
from contract import INF, MAX, NAN, SHAPE, VALUE, Row, example_values
from scipy.signal import place_poles

import _bounds
from flexctl import _core, reference
from flexctl import _testing as testing
from flexctl.papers.plants._lti import zoh
from flexctl.reference import StateFeedback as Reference

Core = _core.StateFeedback
BOUND = math.sqrt(np.finfo(float).max) / 64


def two_mode_model(dt=2e-4):
    """Two lightly damped modes (2 kHz and 7 kHz, 2 % damping) in modal coordinates, by exact ZOH."""
    w, z = 2 * np.pi * np.array([2e3, 7e3]), 0.02
    a = np.zeros((4, 4))
    b = np.zeros((4, 1))
    for i in range(2):
        a[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, 1.0], [-w[i] ** 2, -2 * z * w[i]]]
        b[2 * i + 1, 0] = w[i] ** 2 * (1.0 if i == 0 else 0.4)
    c = np.array([[1.0, 0.0, 1.0, 0.0]])
    ad, bd = zoh(a, b, dt)
    return ad, bd, c


def gains(ad, bd, c):
    k = place_poles(ad, bd, [0.6, 0.62, 0.5 + 0.2j, 0.5 - 0.2j]).gain_matrix
    l = place_poles(ad.T, c.T, [0.3, 0.32, 0.2 + 0.1j, 0.2 - 0.1j]).gain_matrix.T
    return k, l


def random_model(gen, nx, nu, ny):
    n = gen.uniform(-1.0, 1.0, (nx, nx))
    n *= 0.8 / np.max(np.sum(np.abs(n), axis=1))
    B, C = gen.normal(size=(nx, nu)), gen.normal(size=(ny, nx))
    K, L = 0.5 * gen.normal(size=(nu, nx)), 0.3 * gen.normal(size=(nx, ny))
    return dict(A=n + L @ C, B=B, C=C, K=K, L=L)


# -- shapes ----------------------------------------------------------------------------------------------------------
def test_one_dimensional_vectors_are_one_input_and_one_output():
    ad, bd, c = two_mode_model()
    k, l = gains(ad, bd, c)
    a = Core(ad, bd.ravel(), c.ravel(), k.ravel(), l.ravel(), u_min=-5.0, u_max=5.0)
    b = Core(ad, bd, c, k, l, u_min=-5.0, u_max=5.0)
    assert (a.nx, a.nu, a.ny) == (4, 1, 1)
    cfg = a.config
    assert cfg.B.shape == (4, 1) and cfg.C.shape == (1, 4) and cfg.K.shape == (1, 4) and cfg.L.shape == (4, 1)
    gen = testing.rng(3)
    Y, XR, U = gen.normal(size=(200, 1)), gen.normal(size=(200, 4)), gen.normal(size=(200, 1))
    assert a.run(Y, XR, U).tobytes() == b.run(Y, XR, U).tobytes()
    # a scalar y / u_ff is accepted when ny / nu is 1, and run() takes (T,) records then
    a.reset(), b.reset()
    assert np.array_equal(a.step(0.3, XR[0], 0.1), b.step([0.3], XR[0], [0.1]))
    assert a.run(Y[:, 0], XR, U[:, 0]).shape == (200, 1)


@pytest.mark.parametrize("nx,nu,ny", [(1, 1, 1), (2, 2, 1), (3, 1, 2), (5, 2, 2), (8, 1, 1), (8, 2, 2)])
def test_every_size_equals_the_reference(nx, nu, ny):
    """One padded instantiation serves every size: core == reference (observer and measured-state forms)."""
    gen = testing.rng(100 * nx + 10 * nu + ny)
    m = random_model(gen, nx, nu, ny)
    core, ref = Core(**m, u_min=-1.5, u_max=2.0), Reference(**m, u_min=-1.5, u_max=2.0)
    t = 400
    Y, XR, U = gen.normal(size=(t, ny)), 0.5 * gen.normal(size=(t, nx)), gen.normal(size=(t, nu))
    a = core.run(Y, XR, U)
    b = np.array([ref.step(Y[i], XR[i], U[i]) for i in range(t)])
    # both evaluate every sum in index order, each operation rounded once (the core is built with
    # -ffp-contract=off, Python floats never fuse), so IEEE 754 makes them agree bit for bit on any machine
    assert a.shape == (t, nu) and np.array_equal(a, b)
    assert np.array_equal(core.x_hat, ref.x_hat) and core.k == ref.k == t
    X = gen.normal(size=(t, nx))
    a = np.array([core.step_state(X[i], XR[i], U[i]) for i in range(t)])
    b = np.array([ref.step_state(X[i], XR[i], U[i]) for i in range(t)])
    assert np.array_equal(a, b) and np.array_equal(core.x_hat, X[-1])


# -- the closed loop (Fig. 8) on a matching model --------------------------------------------------------------------
def test_plant_follows_the_nominal_state_exactly_when_model_and_start_match():
    """x_ref from the model driven by u_ff: the deviation e = x - x_ref obeys e' = (A - B K) e + B K eps and the
    observer error eps = x - x_hat obeys eps' = (A - L C) eps, both from 0, so u = u_ff and x = x_ref on every
    step, to rounding.

    The rounding bound is (B) of tests/_bounds.py for z = (e, eps), M = [[A - B K, B K], [0, A - L C]], z(0) = 0
    (the exact trajectory is 0), with the local errors of one step (any order of summation, with or without FMA):
      x_ref: |dr|  <= gamma(n + 1) (|A| |x_ref| + |B| |u_ff|)
      plant: |dx|  <= gamma(n + 1) (|A| |x| + |B| |u|)
      y:     |dy|  <= gamma(n) |C| |x|
      core:  |du|  <= gamma(n + 2) (|u_ff| + |K| |x_hat - x_ref|)       (n differences, n products, n + 1 terms)
             |dxh| <= gamma(n + nu + ny) (|A| |x_hat| + |B| |u|) + gamma(2 n + nu + ny + 1) |L| (|y| + |C| |x_hat|)
    entering as rho_e = |dx| + |dr| + |B| |du|, rho_eps = |dx| + |dxh| + |L| |dy|. The 600 powers of M come from
    an exact similarity to its real Schur form (tests/_bounds.py: SchurRecursion), not from exact powers.
    """
    ad, bd, c = two_mode_model()
    k, l = gains(ad, bd, c)
    sf = Core(ad, bd, c, k, l)
    gen = testing.rng(8)
    t = 600
    n, nu, ny = 4, 1, 1
    uff = np.convolve(gen.normal(size=t), np.ones(20) / 20, mode="same")
    xr = np.zeros((t, 4))
    for i in range(t - 1):
        xr[i + 1] = ad @ xr[i] + bd[:, 0] * uff[i]
    ea, eb, ec, ek, el = (_bounds.exact(v) for v in (ad, bd, c, k, l))
    zero = _bounds.exact(np.zeros((4, 4)))
    m = np.block([[ea - eb @ ek, eb @ ek], [zero, ea - el @ ec]])
    rec = _bounds.SchurRecursion(m)
    g = _bounds.gamma
    x = np.zeros(4)
    bound = np.zeros(8)
    for i in range(t):
        assert np.all(_bounds.abs_diff(x, _bounds.exact(xr[i])) <= bound[:4])
        y, xh = c @ x, sf.x_hat.copy()
        u = sf.step(y, xr[i], [uff[i]])
        # u - u_ff = -K (x_hat - x_ref) + du = -K (e - eps) + du
        du = g(n + 2) * (abs(uff[i]) + _bounds.sum_of_products((k, xh - xr[i])))
        assert np.all(_bounds.abs_diff(u, _bounds.exact([uff[i]])) <= _bounds.sum_of_products((k, bound[:4] + bound[4:]))
                      + du)
        x_next = ad @ x + bd[:, 0] * u[0]
        rho_x = g(n + 1) * _bounds.sum_of_products((ad, x), (bd, u))
        rho_r = g(n + 1) * _bounds.sum_of_products((ad, xr[i]), (bd[:, 0], abs(uff[i])))
        rho_xh = (g(n + nu + ny) * _bounds.sum_of_products((ad, xh), (bd, u))
                  + g(2 * n + nu + ny + 1) * _bounds.sum_of_products((l, np.abs(y) + _bounds.sum_of_products((c, xh)))))
        rho_e = rho_x + rho_r + _bounds.sum_of_products((bd, du))
        rho_eps = rho_x + rho_xh + _bounds.sum_of_products((l, g(n) * _bounds.sum_of_products((c, x))))
        bound = rec.step(np.concatenate([rho_e, rho_eps]))
        x = x_next


def observer_error_against_the_closed_form(observer, plant, steps=40):
    """Drive the two-mode loop (x(0) = 0, x_hat(0) = e0, u_ff random) with ``observer(y, u_ff) -> (u, x_hat)`` and
    ``plant(x, u) -> x_next``; return, per step k, the computed error x - x_hat, the exact -(A - L C)^k e0 (A, L, C
    the doubles of the test, M = A - L C formed exactly) and the bound (B) of tests/_bounds.py on their difference.

    With the same u in the plant and the observer, the computed error obeys e(k+1) = M e(k) + r(k) exactly, with
    r = dx - dxh - L dy the local roundings of the plant step, of the observer step and of y = C x:
      |dx|  <= gamma(n + 1) (|A| |x| + |B| |u|)        (n products and one added product per row)
      |dy|  <= gamma(n) |C| |x|
      |dxh| <= gamma(n + nu + ny) (|A| |x_hat| + |B| |u|) + gamma(2 n + nu + ny + 1) |L| (|y| + |C| |x_hat|)
               (n + nu + ny products per row, each L-product's factor r = y - C x_hat carrying gamma(n + 1))
    in any order of summation, with or without FMA; the final subtraction x - x_hat adds gamma(1) |x - x_hat|.
    The states (~1e5 here, modal velocities) are far larger than the error they differ by, and |M^p| has
    entries up to ~1e6 for small p: that cancellation and condition growth, not a tuned factor, set the bound.
    """
    ad, bd, c = two_mode_model()
    k, l = gains(ad, bd, c)
    n, nu, ny = 4, 1, 1
    e0 = np.array([0.02, -30.0, 0.01, 50.0])
    x = np.zeros(4)
    x_hat = e0.copy()
    rec = _bounds.LinearRecursion(_bounds.exact(ad) - _bounds.exact(l) @ _bounds.exact(c), x - x_hat)
    gen = testing.rng(9)
    out = []
    for _ in range(steps):
        y = c @ x
        u, x_hat_next = observer(y, gen.normal())
        rho = (_bounds.gamma(n + 1) * _bounds.sum_of_products((ad, x), (bd, u))
               + _bounds.gamma(n) * _bounds.sum_of_products((l, _bounds.sum_of_products((c, x))))
               + _bounds.gamma(n + nu + ny) * _bounds.sum_of_products((ad, x_hat), (bd, u))
               + _bounds.gamma(2 * n + nu + ny + 1)
               * _bounds.sum_of_products((l, np.abs(y) + _bounds.sum_of_products((c, x_hat)))))
        x, x_hat = plant(x, u), x_hat_next
        got = x - x_hat
        exact, bound = rec.step(rho)
        out.append((got, exact, bound + _bounds.gamma(1) * np.abs(got)))
    return out


def test_observer_error_is_the_closed_form_power_of_a_minus_lc():
    """The core's x - x_hat against the exact -(A - L C)^k e0, within the rounding bound of the loop."""
    ad, bd, c = two_mode_model()
    k, l = gains(ad, bd, c)
    sf = Core(ad, bd, c, k, l, u_min=-3.0, u_max=3.0)
    e0 = np.array([0.02, -30.0, 0.01, 50.0])
    sf.reset(e0)  # x_hat(0) = e0 while the plant starts at rest: error x - x_hat = -e0

    def observer(y, u_ff):
        u = sf.step(y, np.zeros(4), [u_ff]).copy()
        return u, sf.x_hat.copy()

    steps = observer_error_against_the_closed_form(observer, lambda x, u: ad @ x + bd[:, 0] * u[0])
    for got, exact, bound in steps:
        assert np.all(_bounds.abs_diff(got, exact) <= bound)
    # converged (observer poles <= 0.36): the exact error and the rounding bound are both far below 1e-6 |e0|
    got, exact, bound = steps[-1]
    assert np.max(np.abs(_bounds.to_float(exact)) + bound) < 1e-6 * np.max(np.abs(e0))


def _fma(a: float, b: float, c: float) -> float:
    """a b + c rounded once (the exact rational rounded to the nearest double): a fused multiply-add."""
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def _fused_reversed(m, v, acc=None):
    """m v with each row summed from the last index to the first, every product fused into the addition: an
    evaluation order and rounding pattern other than this machine's BLAS and the core's index order."""
    m = np.atleast_2d(m)
    out = np.zeros(m.shape[0]) if acc is None else np.array(acc, dtype=float)
    for i in range(m.shape[0]):
        s = float(out[i])
        for j in reversed(range(m.shape[1])):
            s = _fma(float(m[i, j]), float(v[j]), s)
        out[i] = s
    return out


def test_the_bound_covers_another_machines_rounding():
    """The same loop evaluated as another CPU might (rows summed in reverse, every product fused: FMA) stays
    within the same bound of the exact closed form: the bound is a property of the operations, not of this
    machine's rounding."""
    ad, bd, c = two_mode_model()
    k, l = gains(ad, bd, c)
    state = {"x_hat": np.array([0.02, -30.0, 0.01, 50.0])}

    def observer(y, u_ff):
        xh = state["x_hat"]
        u = np.clip(_fused_reversed(-k, xh, [u_ff]), -3.0, 3.0)
        r = _fused_reversed(-c, xh, y)
        state["x_hat"] = _fused_reversed(l, r, _fused_reversed(bd, u, _fused_reversed(ad, xh)))
        return u, state["x_hat"].copy()

    def plant(x, u):
        return _fused_reversed(bd, u, _fused_reversed(ad, x))

    steps = observer_error_against_the_closed_form(observer, plant)
    for got, exact, bound in steps:
        assert np.all(_bounds.abs_diff(got, exact) <= bound)


def _dot(row, v) -> float:
    """sum_j row_j v_j in index order, Python floats (each product and sum rounded once)."""
    acc = 0.0
    for a_, b_ in zip(row, v):
        acc += float(a_) * float(b_)
    return acc


def test_observer_sees_the_clamped_input():
    """Double integrator (dt = 0.1), place_poles gains: the core's u and x_hat against the equations in numpy."""
    dt = 0.1
    ad, bd, c = np.array([[1.0, dt], [0.0, 1.0]]), np.array([[dt * dt / 2], [dt]]), np.array([[1.0, 0.0]])
    k = place_poles(ad, bd, [0.8, 0.85]).gain_matrix
    l = place_poles(ad.T, c.T, [0.4, 0.5]).gain_matrix.T
    sf = Core(ad, bd, c, k, l, u_min=-0.5, u_max=0.8)
    gen = testing.rng(10)
    xh = np.zeros(2)
    clamped = 0
    for _ in range(300):
        y, xr, uff = 0.02 * gen.normal(size=1), 0.05 * gen.normal(size=2), 0.5 * gen.normal(size=1)
        # the equations with every sum in index order and each operation rounded once, as the core evaluates
        # them (built with -ffp-contract=off): IEEE 754 makes the two agree bit for bit, whatever BLAS would do
        raw = uff[0] - _dot(k[0], [xh[0] - xr[0], xh[1] - xr[1]])
        u = np.array([min(max(raw, -0.5), 0.8)])
        clamped += int(raw != u[0])
        r = float(y[0]) - _dot(c[0], xh)
        xh = np.array([(_dot(ad[i], xh) + float(bd[i, 0]) * float(u[0])) + float(l[i, 0]) * r for i in range(2)])
        assert np.array_equal(sf.step(y, xr, uff), u)
        assert np.array_equal(sf.x_hat, xh)
    assert 30 <= clamped <= 270  # both regimes exercised


# -- argument errors, reset, faults ----------------------------------------------------------------------------------
def good(**over):
    m = random_model(testing.rng(21), 3, 1, 2)
    return dict(m, **over)


@pytest.mark.parametrize("i,name,shape", [(0, "y", "(2,)"), (1, "x_ref", "(3,)"), (2, "u_ff", "(1,)")])
def test_step_errors_name_the_argument(i, name, shape):
    sf = Core(**good())
    args = [np.zeros(2), np.zeros(3), np.zeros(1)]
    args[i] = np.zeros(4)
    with pytest.raises(ValueError, match=rf"^{name}: expected shape {re.escape(shape)}"):
        sf.step(*args)
    for bad in ("0.1", None, [1j, 0, 0], True):
        args[i] = bad
        with pytest.raises(TypeError, match=rf"^{name}:"):
            sf.step(*args)
    assert sf.k == 0 and sf.fault_count == 0


@pytest.mark.parametrize("i,name", [(0, "Y"), (1, "XR"), (2, "UFF")])
def test_run_errors_name_the_argument(i, name):
    sf = Core(**good())
    args = [np.zeros((5, 2)), np.zeros((5, 3)), np.zeros((5, 1))]
    args[i] = np.zeros((4, args[i].shape[1]))  # T disagrees with Y's (or Y's with XR's)
    if i == 0:
        args[0] = np.zeros((5, 3))
    with pytest.raises(ValueError, match=rf"^{name}:"):
        sf.run(*args)


def test_reset_x0():
    sf = Core(**good())
    sf.step(np.ones(2), np.zeros(3), np.zeros(1))
    sf.reset([0.1, 0.2, 0.3])
    assert np.array_equal(sf.x_hat, [0.1, 0.2, 0.3]) and sf.k == 0 and not sf.fault and sf.fault_count == 0
    for bad, exc in ((np.zeros(2), ValueError), ([0.0, math.nan, 0.0], ValueError), ([0.0, 2 * BOUND, 0.0], ValueError),
                     ("x", TypeError), ([1j, 0, 0], TypeError)):
        with pytest.raises(exc, match="^x0:"):
            sf.reset(bad)
        assert np.array_equal(sf.x_hat, [0.1, 0.2, 0.3])  # unchanged
    sf.reset()
    assert np.array_equal(sf.x_hat, np.zeros(3))


def test_fault_holds_the_output_and_the_state():
    sf = Core(**good(u_min=0.25, u_max=4.0))
    assert np.array_equal(sf.u, [0.25])  # clamp(0, u_min, u_max) before the first good step
    assert np.array_equal(sf.step([math.nan, 0.0], np.zeros(3), [0.0]), [0.25]) and sf.fault
    u = sf.step([0.1, 0.2], np.zeros(3), [1.0])
    xh, k = sf.x_hat.copy(), sf.k
    for bad in ([math.inf, 0.0], [0.0, -1.01 * BOUND]):
        assert np.array_equal(sf.step(bad, np.zeros(3), [1.0]), u) and sf.fault
        assert np.array_equal(sf.x_hat, xh) and sf.k == k
    assert sf.fault_count == 3


def test_config_round_trip_and_validate():
    g = good(u_min=-1.0, u_max=1.0)
    cfg = Core.Config(**g)
    assert (cfg.nx, cfg.nu, cfg.ny) == (3, 1, 2)
    assert Core.validate(cfg)
    sf = Core(**g)
    back = sf.config
    for name in ("A", "B", "C", "K", "L"):
        np.testing.assert_array_equal(getattr(back, name), np.asarray(g[name]).reshape(getattr(back, name).shape))
    for cfg_ in (Core.Config(), Core.Config(**good()), Core(**good()).config):  # the same default by every road
        assert (cfg_.u_min, cfg_.u_max) == (-MAX, MAX)
    cfg.A = np.full((3, 3), math.nan)
    res = Core.validate(cfg)
    assert not res and res.field == "A" and res.status == _core.Status.NotFinite
    with pytest.raises(ValueError, match="^A: expected shape \\(3, 3\\)"):
        cfg.A = np.eye(4)
    with pytest.raises(ValueError, match="^A:"):
        sf.configure(cfg)
    np.testing.assert_array_equal(sf.config.A, g["A"])  # the old one kept
    assert "StateFeedback.Config(A=" in repr(sf.config)


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
# A contracting innovation loop by construction: A = N + L C (+ B K with unbounded u), ||N||_inf <= 0.8, so that a
# huge-but-storable y (or x_ref) accepted on one step is forgotten geometrically and the next moderate step never
# pushes the estimate past the storable bound sqrt(max) / 64 (the fault rule of the header and of the reference).
def sf_good(nx: int, nu: int, ny: int, seed: int, limits: tuple) -> dict:
    gen = testing.rng(seed)
    n = gen.uniform(-1.0, 1.0, (nx, nx))
    n *= 0.8 / np.max(np.sum(np.abs(n), axis=1))
    B, C = gen.normal(size=(nx, nu)), gen.normal(size=(ny, nx))
    K, L = 0.5 * gen.normal(size=(nu, nx)), 0.3 * gen.normal(size=(nx, ny))
    A = n + L @ C + (B @ K if limits[1] == MAX else 0.0)
    squeeze = lambda m: m.ravel() if 1 in m.shape else m  # NU = 1 / NY = 1 passed as 1-D vectors
    return dict(A=A, B=squeeze(B) if nu == 1 else B, C=squeeze(C) if ny == 1 else C, K=squeeze(K) if nu == 1 else K,
                L=squeeze(L) if ny == 1 else L, u_min=limits[0], u_max=limits[1])


def sf_inputs(nx: int, nu: int, ny: int):
    def gen_inputs(gen, t):
        y = np.cumsum(0.05 * gen.normal(size=(t, ny)), axis=0) + 0.01 * gen.normal(size=(t, ny))
        xr = np.cumsum(0.02 * gen.normal(size=(t, nx)), axis=0)
        uff = 0.5 * gen.normal(size=(t, nu))
        return [y, xr, uff]
    return gen_inputs


def sf_poison(gen, inp, i, v):
    a = inp[int(gen.integers(0, 3))]
    a[i, int(gen.integers(0, a.shape[1]))] = v


def sf_invalid(good: dict) -> tuple:
    nx = good["A"].shape[0]
    def with_entry(name, v):
        m = np.array(good[name], dtype=float)
        m.flat[m.size // 2] = v
        return {name: m}
    return (
        ("A", with_entry("A", NAN), VALUE, "both"),
        ("A", with_entry("A", INF), VALUE, "both"),
        ("A", with_entry("A", -1e153), VALUE, "both"),  # above sqrt(max) / 64 = 2.09e152
        ("B", with_entry("B", NAN), VALUE, "both"),
        ("C", with_entry("C", -INF), VALUE, "both"),
        ("K", with_entry("K", 1e300), VALUE, "both"),
        ("L", with_entry("L", NAN), VALUE, "both"),
        ("u_min", dict(u_min=1.0, u_max=1.0), VALUE, "both"),
        ("u_min", dict(u_min=3.0, u_max=-3.0), VALUE, "both"),
        ("u_min", dict(u_min=NAN), VALUE, "both"),
        ("u_max", dict(u_max=NAN), VALUE, "both"),
        ("u_min", dict(u_min=INF, u_max=INF), VALUE, "both"),
        ("A", dict(A=np.ones((nx, nx - 1))), SHAPE, "both"),  # not square
        ("B", dict(B=np.ones(nx + 1)), SHAPE, "both"),
        ("C", dict(C=np.ones((1, nx + 1))), SHAPE, "both"),
        ("K", dict(K=np.ones((2, nx))), SHAPE, "both"),  # NU = 1 from B
        ("L", dict(L=np.ones((nx, 2))), SHAPE, "both"),  # NY = 1 from C
        ("A", dict(A=np.eye(9)), SHAPE, "core"),  # the binding's capacity: nx <= 8
        ("B", dict(B=np.ones((nx, 3))), SHAPE, "core"),  # nu <= 2
        ("C", dict(C=np.ones((3, nx))), SHAPE, "core"),  # ny <= 2
    )


def sf_row(id: str, nx: int, nu: int, ny: int, seed: int, limits: tuple) -> Row:
    good = sf_good(nx, nu, ny, seed, limits)
    return Row(
        id=id,
        core=_core.StateFeedback,
        reference=reference.StateFeedback,
        good=good,
        invalid=sf_invalid(good) if nu == 1 and ny == 1 else (),
        limits=lambda cfg: (cfg["u_min"], cfg["u_max"]),
        inputs=sf_inputs(nx, nu, ny),
        args=lambda inp, i: tuple(a[i] for a in inp),
        batch=lambda inp: tuple(inp),
        poison=sf_poison,
        method_args={"step": (np.zeros(ny), np.zeros(nx), np.zeros(nu)),
                     "step_state": (np.zeros(nx), np.zeros(nx), np.zeros(nu)),
                     "run": (np.zeros((2, ny)), np.zeros((2, nx)), np.zeros((2, nu))), "reset": (None,)},
    )


ROWS = (
    sf_row("state_feedback_4", 4, 1, 1, 1101, (-2.0, 2.0)),  # the bench shape: nx = 4, nu = ny = 1, observer form
    sf_row("state_feedback_3x2x2", 3, 2, 2, 1102, (-MAX, MAX)),
)


def test_example_shows_what_it_says():
    """examples/08_state_feedback.py (mirrored by its C++ twin, tests/test_examples.py): the actuator saturates, yet the observer fed the clamped u converges and the mass is regulated to rest."""
    v = example_values("state_feedback")
    assert v["peak_u"] == [20.0]
    assert v["estimate_error"][0] == 1.0
    assert v["final_estimate_error"][0] < 1e-12
    assert abs(v["final_x"][0]) < 1e-9
