"""Smcpe.run_linear_plant (the closed loop with a discrete LTI plant, in C++) against the same loop in Python:
flexctl.sim.run_closed_loop with the _core controller's step() and with flexctl.reference.Smcpe."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from flexctl import _core, reference, sim
from flexctl import _testing as testing
from flexctl.papers.demos import two_mass as tm
from flexctl.papers.plants import TwoMass

import _bounds as bounds

NAN, INF = math.nan, math.inf


class PythonLoop:
    """A _core controller seen through step() only: run_closed_loop takes its Python loop."""

    def __init__(self, ctl):
        self.M, self.N, self.step = ctl.M, ctl.N, ctl.step


def assert_same(got, want, rtol=1e-12):
    """Bitwise equal, or within ``rtol`` of the run's scale (max |want|); NaN exactly where ``want`` is NaN."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    if got.tobytes() == want.tobytes():
        return
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    scale = max(1.0, float(np.max(np.abs(want[ok]), initial=0.0)))
    np.testing.assert_allclose(got[ok], want[ok], rtol=0.0, atol=rtol * scale)


def two_mass_loop(k, n, method="TO-SMCPE"):
    plant = TwoMass(tm.M1, tm.M2, k)
    ad, bd = plant.discretize(tm.DT)
    return ad, bd, plant.measure(np.eye(4), tm.K_NOMINAL).T, tm.reference(method, None, n, tm.DT)


def two_mass_reference():
    b = TwoMass(tm.M1, tm.M2, tm.K_NOMINAL).nominal_input_gain(tm.K_NOMINAL)
    return reference.Smcpe(tm.DT, list(tm.SURFACE), tm.P_GAIN, tm.K_SWITCH, tm.EPS, b, -tm.U_MAX, tm.U_MAX)


SMCPE_2X2 = dict(dt=1e-3, surface=[[2.0], [3.0]], P=[1.0, 2.0], k=[0.5, 0.8], eps=[0.05, 0.1],
                 B=[[1.0, 0.2], [-0.1, 0.9]], u_min=[-2.0, -1.5], u_max=[2.0, 1.5])


def random_plant(seed, t=3000, dt=1e-3):
    """A random stable discrete plant with 3 states and 2 inputs, x' = (I + dt Ac) x + dt Bc u, measured by y = C x
    as M = 2 coordinates of order N = 1; an SMCPE for it (nominal B = C Bc D^-1, so eig(B_true B^-1) = D in
    (0.7, 1.3)), sinusoidal desired positions and velocities, a random x0."""
    gen = testing.rng(seed)
    ac = gen.normal(size=(3, 3))
    ac -= (max(np.linalg.eigvals(ac).real) + gen.uniform(0.5, 2.0)) * np.eye(3)
    a = np.eye(3) + dt * ac
    bc = gen.normal(size=(3, 2))
    c = gen.normal(size=(2, 3))
    b_nom = (c @ bc) / gen.uniform(0.7, 1.3, 2)
    t_k = np.arange(t) * dt
    f, ph, amp = gen.uniform(0.5, 2.0, (2, 1)), gen.uniform(0.0, 6.0, (2, 1)), gen.uniform(0.2, 1.0, (2, 1))
    xd = np.stack([amp * np.sin(f * t_k + ph), amp * f * np.cos(f * t_k + ph)], axis=-1).transpose(1, 0, 2)
    u_lim = np.abs(b_nom).max() * gen.uniform(2.0, 5.0, (2, 2))
    cfg = dict(dt=dt, surface=np.zeros((2, 0)), P=gen.uniform(0.5, 5.0, 2), k=gen.uniform(0.1, 2.0, 2),
               eps=gen.uniform(0.01, 0.5, 2), B=b_nom, u_min=-u_lim[0], u_max=u_lim[1])
    assert max(abs(np.linalg.eigvals(a))) < 1.0
    return a, dt * bc, c, np.ascontiguousarray(xd), gen.normal(size=3), cfg


def controller_state(ctl):
    return [np.asarray(getattr(ctl, p)) for p in ("u", "s", "perturbation")] + [ctl.fault, ctl.fault_count]


# -- C++ == the Python loop with the same controller ------------------------------------------------------------------
# 1.5e4 closed-loop steps through a Python-loop controller at three stiffnesses (test_faults_match and the
# reference-loop tests keep that equality in the fast tier)
@pytest.mark.slow
@pytest.mark.parametrize("k", [0.3, 1.0, 12.0])  # near both ends of the stable range and the nominal k
def test_two_mass_equals_python_loop(k):
    ad, bd, c, xd = two_mass_loop(k, 15000)  # to the end of the 14.8 s move
    fast, slow = tm.controller(), tm.controller()
    s1, u1 = sim.run_closed_loop(fast, ad, bd, c, xd, state_bound=tm.DIVERGED)
    s2, u2 = sim.run_closed_loop(PythonLoop(slow), ad, bd, c, xd, state_bound=tm.DIVERGED)
    assert s1.shape == (15001, 4) and u1.shape == (15000, 1) and np.all(np.isfinite(s1))
    assert_same(s1, s2)
    assert_same(u1, u2)
    for a, b in zip(controller_state(fast), controller_state(slow)):
        assert_same(a, b)


def test_two_mass_shaped_reference_equals_python_loop():
    ad, bd, c, xd = two_mass_loop(0.7, 10000, "SI-SMCPE")  # the staircase ends at 8.9 s
    s1, u1 = _core.Smcpe.run_linear_plant(tm.controller(), ad, bd, c, xd)
    s2, u2 = sim.run_closed_loop(PythonLoop(tm.controller()), ad, bd, c, xd)
    assert_same(s1, s2)
    assert_same(u1, u2)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])  # 1-4 spend much of the run at the actuator limits
def test_random_stable_plant_equals_python_loop(seed):
    a, b, c, xd, x0, cfg = random_plant(seed)
    fast, slow = _core.Smcpe(**cfg), _core.Smcpe(**cfg)
    s1, u1 = fast.run_linear_plant(a, b, c, xd, x0)
    s2, u2 = sim.run_closed_loop(PythonLoop(slow), a, b, c, xd, x0)
    assert s1.shape == (xd.shape[0] + 1, 3) and u1.shape == (xd.shape[0], 2) and np.all(np.isfinite(s1))
    np.testing.assert_array_equal(s1[0], x0)
    assert_same(s1, s2)
    assert_same(u1, u2)
    for p, q in zip(controller_state(fast), controller_state(slow)):
        assert_same(p, q)


def test_state_carries_over_like_repeated_steps():
    """Two halves after each other == one run (the controller's state carries over, as with run())."""
    a, b, c, xd, x0, cfg = random_plant(5)
    s, u = _core.Smcpe(**cfg).run_linear_plant(a, b, c, xd, x0)
    parts = _core.Smcpe(**cfg)
    h = xd.shape[0] // 2
    s_a, u_a = parts.run_linear_plant(a, b, c, xd[:h], x0)
    s_b, u_b = parts.run_linear_plant(a, b, c, xd[h:], s_a[-1])
    assert np.concatenate([s_a, s_b[1:]]).tobytes() == s.tobytes()
    assert np.concatenate([u_a, u_b]).tobytes() == u.tobytes()


def test_empty_run_and_default_arguments():
    ctl = _core.Smcpe(**SMCPE_2X2)
    s, u = ctl.run_linear_plant(np.eye(3), np.zeros((3, 2)), np.zeros((4, 3)), np.zeros((0, 2, 3)))
    assert s.shape == (1, 3) and u.shape == (0, 2) and not s.any()
    s, u = tm.controller().run_linear_plant(A=np.eye(2), B=[1.0, 0.0], C=np.zeros((4, 2)), XD=np.zeros((5, 5)))
    assert s.shape == (6, 2) and u.shape == (5, 1)


# -- C++ == the reference controller, replayed along the C++ run -------------------------------------------------------
class Replay:
    """A controller that returns the inputs of a recorded run, one per step: the Python loop then propagates the
    plant alone."""

    def __init__(self, m, n, inputs):
        self.M, self.N, self._u = m, n, iter(inputs)

    def step(self, x, xd):
        return next(self._u)


def index_order_dot(p, z):
    """p @ z summed column by column in index order, as the C++ loop and sim.run_closed_loop's Python loop sum."""
    acc = p[:, 0] * z[0]
    for j in range(1, p.shape[1]):
        acc = acc + p[:, j] * z[j]
    return acc


def input_difference_bound(cfg, y, xd, u, faults=None):
    """Componentwise bound E_k on |u_core(k) - u_ref(k)| when both controllers (the C++ core and
    flexctl.reference.Smcpe, which evaluate eq. 10-15 of Jalili & Olgac (1998) with different operations: k (s /
    eps) against k (s (1/eps)), LAPACK's B^-1 against a closed-form one) are stepped along the same measurements
    ``y`` (T, M, N), with faults exactly at the steps where ``faults`` (T,) is true (none by default).

    Rounding model of Higham (2002), sec. 2.2 and 3.1 (gamma(n) of tests/_bounds.py), first order, each bound for
    one implementation against exact arithmetic and doubled for the difference of two:

    * s (eq. 10) and xi (eq. 13) are sums of N terms c e with e = x - xd: within gamma(N + 2) of the sums of
      |c| (|x| + |xd|) (Higham eq. 3.5, any order);
    * k sat(s / eps) (eq. 14) is k / eps Lipschitz in s (clip is 1-Lipschitz) plus gamma(3) k |s| / eps of its own;
    * w adds five terms (gamma(5) of their moduli) and xhat = (x_N-1 - x_last) / dt (eq. 15) rounds three times
      (1 / dt, the difference, the product);
    * B^-1: each inverse is within gamma(4 M + 4) |B^-1| |B| |B^-1| of the exact one (the scaling by max|B_ij| and the
      closed form or LU, Higham 2002, sec. 14.1 and Thm. 14.3, first order);
    * B^-1 d is M products (gamma(M));
    * the increment form u_k = clip(base + B^-1 d_k) carries the difference of its base on (clip is 1-Lipschitz)
      and rounds the sum once: E_k = E_base (1 + 2 u) + rho_k + 2 u |u_k|, a bound linear in the run's length.
      A primed step has base u_(k-1) and the fresh xhat; a step after a fault (or the first) is not primed: its
      base is u_e, the output before the last primed commit, and its xhat is xhat_e, that commit's estimate
      (the class docstring of flexctl.reference.Smcpe), so it carries the bound of that older output and of that
      older estimate. A fault holds u in both, exactly: E_k = E_(k-1).
    """
    dt, c, P, k, eps, b = (np.asarray(cfg[f], float) for f in ("dt", "surface", "P", "k", "eps", "B"))
    m, n = y.shape[1], y.shape[2]
    faults = np.zeros(y.shape[0], bool) if faults is None else np.asarray(faults, bool)
    b_inv = np.linalg.inv(b)
    abs_inv = np.abs(b_inv)
    d_inv = 2.0 * bounds.gamma(4 * m + 4) * (abs_inv @ np.abs(b) @ abs_inv)
    g_sum = bounds.gamma(n + 2)
    out = np.empty((y.shape[0], m))
    e_prev = np.zeros(m)  # bound for the held u
    e_base_e, xhat_abs_e = np.zeros(m), np.zeros(m)  # for u_e and xhat_e (0 after reset, exactly)
    primed, last = False, None
    for t in range(y.shape[0]):
        if faults[t]:
            out[t] = e_prev
            primed = False
            continue
        x, r = np.abs(y[t]), np.abs(xd[t])
        s_abs = x[:, n - 1] + r[:, n - 1] + np.sum(np.abs(c) * (x[:, : n - 1] + r[:, : n - 1]), axis=1)
        xi_abs = np.sum(np.abs(c) * (x[:, 1:] + r[:, 1:n]), axis=1)
        ds = g_sum * s_abs
        dsat = np.minimum(k * ds / eps + bounds.gamma(3) * k * s_abs / eps, 2.0 * k)
        w_abs = P * s_abs + k + r[:, n] + xi_abs
        dw = P * ds + dsat + g_sum * xi_abs + bounds.gamma(5) * w_abs
        if primed:
            xhat_abs, e_base = (x[:, n - 1] + np.abs(y[last, :, n - 1])) / dt, e_prev
        else:
            xhat_abs, e_base = xhat_abs_e, e_base_e
        dd = 2.0 * (dw + bounds.gamma(3) * xhat_abs + bounds.gamma(2) * (w_abs + xhat_abs))
        d_abs = w_abs + xhat_abs
        rho = abs_inv @ dd + d_inv @ d_abs + 2.0 * bounds.gamma(m) * (abs_inv @ d_abs)
        if primed:
            xhat_abs_e, e_base_e = xhat_abs, e_prev
        e_prev = e_base * (1.0 + 2.0 * bounds.U) + rho + 2.0 * bounds.U * np.abs(u[t])
        out[t] = e_prev
        primed, last = True, t
    return bounds.inflate(out, 8 * (m + n) + 8)


def assert_reference_replay(a, b, c, xd, x0, cfg, ref):
    """The C++ closed loop is (1) bitwise the plant x' = A x + B u propagated in index order with its own inputs
    (the core is built with -ffp-contract=off, so the same operations in the same order round alike), and (2) its
    inputs are the reference controller's, stepped along the same measurements, within the derived
    :func:`input_difference_bound`. Comparing two closed loops directly would let the loop's feedback amplify
    rounding differences by a factor no operation count bounds."""
    s1, u1 = _core.Smcpe(**cfg).run_linear_plant(a, b, c, xd, x0) if isinstance(cfg, dict) else cfg
    m = u1.shape[1]
    n = xd.shape[-1] - 1
    s2, u2 = sim.run_closed_loop(Replay(m, n, u1), a, b, c, xd, x0)
    assert s1.tobytes() == s2.tobytes()
    y = np.array([index_order_dot(np.asarray(c, float), s1[t]).reshape(m, n) for t in range(xd.shape[0])])
    xd3 = np.asarray(xd, float).reshape(xd.shape[0], m, n + 1)
    faults = ~np.all(np.isfinite(xd3), axis=(1, 2))  # a non-finite xd always faults (flexctl.reference.Smcpe)
    u_ref, ref_faults = [], []
    for t in range(xd.shape[0]):
        u_ref.append(ref.step(y[t], xd3[t]))
        ref_faults.append(ref.fault)
    u_ref = np.array(u_ref)
    np.testing.assert_array_equal(ref_faults, faults)  # the discrete decision: the same steps, by construction
    bound = input_difference_bound(ref.config, y, xd3, u1, faults)
    err = np.abs(u1 - u_ref)
    assert np.all(err <= bound), float(np.max(err / bound))
    return float(np.max(err / bound))


@pytest.mark.parametrize("k", [0.5, 3.5])
def test_two_mass_equals_reference_loop(k):
    ad, bd, c, xd = two_mass_loop(k, 2500)
    ctl, ref = tm.controller(), two_mass_reference()
    run = ctl.run_linear_plant(ad, bd, c, xd)
    assert_reference_replay(ad, bd, c, xd, np.zeros(ad.shape[0]), run, ref)
    assert ctl.fault_count == ref.fault_count == 0


@pytest.mark.parametrize("seed", [6, 7])  # tracking, inside the actuator limits
def test_random_stable_plant_equals_reference_loop(seed):
    a, b, c, xd, x0, cfg = random_plant(seed, t=2000)
    assert_reference_replay(a, b, c, xd, x0, cfg, reference.Smcpe(**cfg))


# -- divergence ------------------------------------------------------------------------------------------------------------
def unstable_plant(growth):
    a = np.diag([growth, 0.5])
    return a, np.array([[1e-3], [1e-3]]), np.array([[1.0, 0.0], [0.0, 1.0]]), np.zeros((400, 1, 3)), np.array([1.0, 0.0])


SMCPE_1X2 = dict(dt=1e-3, surface=[2.0], P=1.0, k=0.5, eps=0.1, B=1.0, u_min=-1.0, u_max=1.0)


@pytest.mark.parametrize("growth, bound", [(1.05, 1e3), (1e10, INF)], ids=["bound", "overflow"])
def test_divergence_fills_nan_from_the_same_step(growth, bound):
    a, b, c, xd, x0 = unstable_plant(growth)
    runs = [sim.run_closed_loop(obj, a, b, c, xd, x0, bound)
            for obj in (_core.Smcpe(**SMCPE_1X2), PythonLoop(_core.Smcpe(**SMCPE_1X2)), reference.Smcpe(**SMCPE_1X2))]
    s, u = runs[0]
    bad = np.flatnonzero(np.isnan(s[:, 0]))
    assert bad.size, "the run should diverge"
    k = int(bad[0]) - 1  # x_{k+1} left the bound
    assert 0 < k < xd.shape[0] - 1
    assert np.all(np.isnan(s[k + 1 :])) and np.all(np.isfinite(s[: k + 1])) and np.all(np.abs(s[: k + 1]) <= bound)
    assert np.all(np.isnan(u[k + 1 :])) and np.all(np.isfinite(u[: k + 1]))
    for s2, u2 in runs[1:]:
        assert_same(s, s2)
        assert_same(u, u2)


def test_bound_applies_to_every_state():
    a, b, c, xd, x0 = unstable_plant(1.05)
    x0 = np.array([0.0, 2.0])  # only the second state starts above the bound; x_1 = (0, 1 + ...)
    s, _ = _core.Smcpe(**SMCPE_1X2).run_linear_plant(a, b, c, xd, x0, 0.5)
    np.testing.assert_array_equal(s[0], x0)  # x0 itself is not checked
    assert np.all(np.isnan(s[1:]))
    s, _ = _core.Smcpe(**SMCPE_1X2).run_linear_plant(a, b, c, xd, x0, 1.5)
    assert np.all(np.isfinite(s[1]))


# -- faults --------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("where", [[100], [100, 101, 102, 700], [1499]])
def test_faults_match(where):
    """Faults on NaN desired values: the C++ loop is bitwise the Python loop with the same controller and bitwise
    its own plant replayed; the reference controller, stepped along the C++ run's measurements, faults at the same
    steps, holds the same inputs and otherwise stays within :func:`input_difference_bound` (which follows the
    unprimed steps after each fault)."""
    ad, bd, c, xd = two_mass_loop(1.0, 1500)
    xd = xd.copy()
    for i in where:
        xd[i, 3 if i % 2 else 4] = NAN  # a desired derivative of the surface (3) or the feed-forward (4)
    core, slow, ref = tm.controller(), tm.controller(), two_mass_reference()
    s, u = sim.run_closed_loop(core, ad, bd, c, xd)
    s2, u2 = sim.run_closed_loop(PythonLoop(slow), ad, bd, c, xd)
    assert s.tobytes() == s2.tobytes() and u.tobytes() == u2.tobytes()  # the same controller, the same operations
    assert_reference_replay(ad, bd, c, xd, np.zeros(ad.shape[0]), (s, u), ref)
    assert np.all(np.isfinite(s))
    for i in where:
        assert u[i, 0] == u[i - 1, 0]  # held
    assert core.fault_count == slow.fault_count == ref.fault_count == len(where)
    assert core.fault == slow.fault == ref.fault == (where[-1] == 1499)


# -- errors ----------------------------------------------------------------------------------------------------------------
GOOD = dict(A=np.eye(3), B=np.zeros((3, 2)), C=np.zeros((4, 3)), XD=np.zeros((5, 2, 3)), x0=None, state_bound=INF)
BAD = [
    ("A", np.eye(3)[:2], ValueError), ("A", np.ones(3), ValueError), ("A", np.zeros((0, 0)), ValueError),
    ("A", np.eye(3, dtype=bool), TypeError), ("A", np.eye(3) * 1j, TypeError), ("A", "eye", TypeError),
    ("A", None, TypeError),
    ("B", np.zeros((3, 3)), ValueError), ("B", np.zeros((2, 3)), ValueError), ("B", np.zeros(3), ValueError),
    ("B", None, TypeError), ("B", [[True, False]] * 3, TypeError),
    ("C", np.zeros((3, 4)), ValueError), ("C", np.zeros((2, 2, 3)), ValueError), ("C", np.zeros((4, 2)), ValueError),
    ("C", None, TypeError), ("C", np.zeros((4, 3), dtype=complex), TypeError),
    ("XD", np.zeros((5, 2, 2)), ValueError), ("XD", np.zeros((5, 6)), ValueError), ("XD", np.zeros(6), ValueError),
    ("XD", np.zeros((5, 3, 3)), ValueError), ("XD", None, TypeError), ("XD", np.zeros((5, 2, 3), dtype=object), TypeError),
    ("x0", np.zeros(2), ValueError), ("x0", np.zeros((3, 1)), ValueError), ("x0", "abc", TypeError),
    ("x0", [True, False, True], TypeError),
    ("state_bound", -1.0, ValueError), ("state_bound", NAN, ValueError), ("state_bound", "big", TypeError),
    ("state_bound", None, TypeError), ("state_bound", True, TypeError),
]


@pytest.mark.parametrize("impl", ["core", "python"])
@pytest.mark.parametrize("name, value, exc", BAD, ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(BAD)])
def test_bad_arguments_name_the_parameter(impl, name, value, exc):
    ctl = _core.Smcpe(**SMCPE_2X2) if impl == "core" else reference.Smcpe(**SMCPE_2X2)
    kw = dict(GOOD, **{name: value})
    with pytest.raises(exc, match=f"^{name}: "):
        sim.run_closed_loop(ctl, **kw)


def test_integer_and_non_contiguous_arrays_are_converted():
    a, b, c, xd, x0, cfg = random_plant(6, t=500)
    want = _core.Smcpe(**cfg).run_linear_plant(a, b, c, xd, x0)
    got = _core.Smcpe(**cfg).run_linear_plant(np.asfortranarray(a), b.tolist(), np.asfortranarray(c), xd.tolist(),
                                              list(x0), np.float32(INF))
    for p, q in zip(got, want):
        assert p.tobytes() == q.tobytes()
    s, _ = _core.Smcpe(**cfg).run_linear_plant(np.eye(3, dtype=np.int64), np.zeros((3, 2), np.int32), c, xd[:5], [1, 2, 3], 10)
    np.testing.assert_array_equal(s, np.tile([1.0, 2.0, 3.0], (6, 1)))


def test_object_without_init_raises_type_error():
    obj = _core.Smcpe.__new__(_core.Smcpe)
    for call in (lambda: obj.run_linear_plant(**GOOD),
                 lambda: sim.run_closed_loop(obj, **GOOD)):
        with pytest.raises(TypeError, match="^Smcpe: __init__ was not called"):
            call()


def test_busy_while_the_loop_runs_without_the_gil():
    """A long run releases the GIL; the same object is refused meanwhile (the shared busy guard)."""
    ctl = _core.Smcpe(**SMCPE_1X2)
    t = 1_000_000
    a, b, c = np.diag([0.9, 0.5]), np.array([[1e-3], [1e-3]]), np.eye(2)
    xd = np.zeros((t, 3))
    result = {}
    worker = threading.Thread(target=lambda: result.setdefault("run", ctl.run_linear_plant(a, b, c, xd)))
    refused = []
    worker.start()
    while worker.is_alive() and not refused:
        try:
            ctl.fault_count
        except RuntimeError as exc:
            refused.append(str(exc))
    worker.join()
    assert refused and "in use" in refused[0]
    assert result["run"][0].shape == (t + 1, 2)
    assert isinstance(ctl.fault_count, int)  # usable again
