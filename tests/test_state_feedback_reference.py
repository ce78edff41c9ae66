"""flexctl.reference.StateFeedback: hand-computed steps, the closed forms of pole placement and of the prediction
observer (Franklin, Powell & Workman 1998, sec. 8.1-8.2), validation naming the field, and the fault rule.

The hand-computed numbers below were worked out on paper from the equations, not by running either implementation.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction

import numpy as np
import pytest
from scipy.signal import place_poles

import _bounds
from flexctl import _testing as testing
from flexctl._contract import COUNT_MAX, ConfigError
from flexctl.reference import CommandTable, StateFeedback
from flexctl.reference.state_feedback import BOUND

NAN, INF, MAX = math.nan, math.inf, sys.float_info.max  # MAX: the widest finite limit, "no limit"

# Double integrator at dt = 0.1 (exact ZOH): A = [[1, 0.1], [0, 1]], B = [0.005, 0.1], y = position.
A2 = np.array([[1.0, 0.1], [0.0, 1.0]])
B2 = np.array([0.005, 0.1])
C2 = np.array([1.0, 0.0])


def double_integrator(**kw) -> StateFeedback:
    args = dict(A=A2, B=B2, C=C2, K=[10.0, 5.0], L=[0.5, 2.0], u_min=-1.0, u_max=1.0)
    args.update(kw)
    return StateFeedback(**args)


def plant_rounding(a, b, x, u):
    """Bound on the rounding of the test's plant step a @ x + b @ u (n + nu products per row, any order or FMA:
    tests/_bounds.py)."""
    return _bounds.gamma(a.shape[1] + b.shape[1]) * _bounds.sum_of_products((a, x), (b, u))


def observer_rounding(a, b, c, l_, x_hat, u, y):
    """Bound on the rounding of one observer step A x_hat + B u + L (y - C x_hat) in any order (tests/_bounds.py):
    n + nu + ny products per row, each L-product's factor y - C x_hat carrying gamma(n + 1) of its own."""
    n, nu, ny = a.shape[1], b.shape[1], c.shape[0]
    return (_bounds.gamma(n + nu + ny) * _bounds.sum_of_products((a, x_hat), (b, u))
            + _bounds.gamma(2 * n + nu + ny + 1)
            * _bounds.sum_of_products((l_, np.abs(y) + _bounds.sum_of_products((c, x_hat)))))


def random_plant(gen, nx, nu, ny):
    """A random discrete plant with eigenvalues inside the unit circle-ish (any will do for the identities)."""
    a = gen.normal(size=(nx, nx))
    a *= 0.9 / max(abs(np.linalg.eigvals(a)))
    return a, gen.normal(size=(nx, nu)), gen.normal(size=(ny, nx))


# -- the law, step by step -------------------------------------------------------------------------------------------
def test_hand_computed_first_two_steps():
    c = double_integrator()
    assert (c.nx, c.nu, c.ny) == (2, 1, 1)
    # step 1: x_hat = 0, x_ref = 0, u_ff = 0 -> u = 0; innovation 0.3 - 0 = 0.3; x_next = L 0.3 = (0.15, 0.6)
    u = c.step(0.3, [0.0, 0.0], 0.0)
    assert u.shape == (1,) and u[0] == 0.0
    np.testing.assert_allclose(c.x_hat, [0.15, 0.6], rtol=1e-15)
    assert c.k == 1 and not c.fault
    # step 2: d = (0.15 - 0.1, 0.6 - 0) = (0.05, 0.6); K d = 0.5 + 3 = 3.5; u = 0.2 - 3.5 = -3.3 -> clamped to -1
    # A x_hat = (0.15 + 0.06, 0.6) = (0.21, 0.6); B u = (-0.005, -0.1); innovation 0.4 - 0.15 = 0.25,
    # L 0.25 = (0.125, 0.5); x_next = (0.21 - 0.005 + 0.125, 0.6 - 0.1 + 0.5) = (0.33, 1.0)
    u = c.step(0.4, [0.1, 0.0], 0.2)
    assert u[0] == -1.0
    np.testing.assert_allclose(c.x_hat, [0.33, 1.0], rtol=1e-14)
    np.testing.assert_array_equal(c.u, [-1.0])
    assert c.k == 2


def test_unclamped_step_and_the_feedforward_sign():
    c = double_integrator(u_min=-MAX, u_max=MAX)
    c.reset([1.0, -2.0])
    # d = (1 - 0.5, -2 - 1) = (0.5, -3); K d = 5 - 15 = -10; u = 0.25 + 10 = 10.25
    u = c.step(1.0, [0.5, 1.0], 0.25)
    assert u[0] == pytest.approx(10.25, rel=1e-15)
    # A x = (0.8, -2); B u = (0.05125, 1.025); innovation 1 - 1 = 0; x_next = (0.85125, -0.975)
    np.testing.assert_allclose(c.x_hat, [0.85125, -0.975], rtol=1e-14)


def test_sums_in_index_order_left_to_right():
    # (K d) with d = (1, 1, 1), K = (1, 1e16, -1e16): ((0 + 1) + 1e16) - 1e16 = 0 in doubles (1e16 + 1 rounds to
    # 1e16, the spacing there is 2), although the exact value is 1: the order of the sum is the SPEC's.
    a = np.eye(3) * 0.5
    c = StateFeedback(a, [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1e16, -1e16], [0.0, 0.0, 0.0])
    c.reset([1.0, 1.0, 1.0])
    assert c.step(0.0, [0.0, 0.0, 0.0], 0.0)[0] == 0.0
    # x_next = A x + B u + L r = (0.5 + 0 + 0, 0.5, 0.5)
    np.testing.assert_array_equal(c.x_hat, [0.5, 0.5, 0.5])


def test_the_observer_is_fed_the_clamped_input():
    # L = 0: the observer is the model alone, x_next = A x_hat + B clamp(u)
    c = double_integrator(L=[0.0, 0.0], u_min=-0.5, u_max=0.25)
    u = c.step(0.0, [-1.0, 0.0], 0.0)  # u = -K (0 - (-1, 0)) = -10 -> -0.5
    assert u[0] == -0.5
    np.testing.assert_allclose(c.x_hat, [-0.0025, -0.05], rtol=1e-15)


def test_measured_state_form():
    c = double_integrator(u_min=-MAX, u_max=MAX)
    # d = (0.2, -0.1); K d = 2 - 0.5 = 1.5; u = 1 - 1.5 = -0.5; x_hat = x
    u = c.step_state([0.2, -0.1], [0.0, 0.0], 1.0)
    assert u[0] == pytest.approx(-0.5, rel=1e-15)
    np.testing.assert_array_equal(c.x_hat, [0.2, -0.1])
    assert c.k == 1


def test_one_dimensional_matrices_are_columns_and_rows():
    c = double_integrator()
    cfg = c.config
    assert cfg["B"].shape == (2, 1) and cfg["C"].shape == (1, 2)
    assert cfg["K"].shape == (1, 2) and cfg["L"].shape == (2, 1)
    np.testing.assert_array_equal(cfg["L"][:, 0], [0.5, 2.0])
    d = StateFeedback(**cfg)  # the 2-D forms give the same controller
    for y in (0.3, -0.2, 0.7):
        np.testing.assert_array_equal(c.step(y, [0.1, 0.0], 0.05), d.step(y, [0.1, 0.0], 0.05))


def test_scalar_plant():
    # NX = NU = NY = 1: x_next = 0.9 x + 2 u + 0.3 (y - x); u = u_ff - 0.4 (x - r)
    c = StateFeedback([[0.9]], [2.0], [1.0], [0.4], [0.3])
    c.reset(1.0)
    u = c.step(2.0, 0.5, 0.1)  # u = 0.1 - 0.2 = -0.1; x_next = 0.9 - 0.2 + 0.3 = 1.0
    assert u[0] == pytest.approx(-0.1, rel=1e-15)
    assert c.x_hat[0] == pytest.approx(1.0, rel=1e-15)


def test_two_inputs_two_outputs_against_the_matrix_form():
    gen = testing.rng(1101)
    a, b, cm = random_plant(gen, 4, 2, 2)
    k, l_ = gen.normal(size=(2, 4)), gen.normal(size=(4, 2)) * 0.1
    c = StateFeedback(a, b, cm, k, l_, u_min=-0.7, u_max=0.9)
    x = np.zeros(4)
    for _ in range(50):
        y, r, f = gen.normal(size=2), gen.normal(size=4), gen.normal(size=2)
        u_expected = np.clip(f - k @ (x - r), -0.7, 0.9)
        x = a @ x + b @ u_expected + l_ @ (y - cm @ x)
        np.testing.assert_allclose(c.step(y, r, f), u_expected, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(c.x_hat, x, rtol=1e-12, atol=1e-13)


def test_run_is_repeated_step():
    gen = testing.rng(1102)
    a, b, cm = random_plant(gen, 3, 1, 1)
    kw = dict(A=a, B=b, C=cm, K=gen.normal(size=(1, 3)), L=0.1 * gen.normal(size=(3, 1)), u_min=-1.0, u_max=1.0)
    Y, XR, UFF = gen.normal(size=(200, 1)), gen.normal(size=(200, 3)), gen.normal(size=(200, 1))
    Y[17, 0] = NAN
    batch = StateFeedback(**kw).run(Y, XR, UFF)
    one = StateFeedback(**kw)
    steps = np.array([one.step(Y[i], XR[i], UFF[i]) for i in range(200)])
    assert batch.shape == (200, 1)
    np.testing.assert_array_equal(batch, steps)
    np.testing.assert_array_equal(StateFeedback(**kw).run(Y[:, 0], XR, UFF[:, 0]), batch)  # 1-D when NY = NU = 1
    with pytest.raises(ValueError, match=r"^XR:"):
        StateFeedback(**kw).run(Y, XR[:, :2], UFF)
    with pytest.raises(ValueError, match=r"^UFF:"):
        StateFeedback(**kw).run(Y, XR, UFF[:100])


# -- closed forms ----------------------------------------------------------------------------------------------------
def placement_tolerance(a, b, k, fsf) -> float:
    """First-order bound on how far the exact eigenvalues of A - B K can lie from the requested poles when K is
    computed by scipy's place_poles (Kautsky, Nichols & Van Dooren 1985: B = [U0 U1] [Z; 0], each column x_j of X
    in the kernel of U1^T (A - p_j I) by a QR factorisation, M = X Lambda X^-1 by one LU solve, K from
    Z^-1 U0^T (M - A); exactly, A - B K = X Lambda X^-1).

    Every step is backward stable, so its rounding leaves a residual R = (A - B K) X - X Lambda of norm at most
    p(n) u (||A||_F + ||B||_F ||K||_F + ||Lambda||_F) ||X||_F (the small-residual property of Householder QR and of
    LU with partial pivoting: Higham 2002, Thm. 19.4 and Thm. 9.4 with sec. 7.1), p(n) = n^3 covering the
    modest constants (n products per entry, n columns, the pivot growth of an n x n LU). Then
    A - B K = X (Lambda + X^-1 R X^-1 X) X^-1 and, Lambda being normal, every eigenvalue of A - B K lies within
    ||X^-1||_F ||R||_F <= p(n) u kappa_F(X) (...) of a pole (Bauer & Fike 1960)."""
    n = a.shape[0]
    x = np.asarray(fsf.X, dtype=complex)
    lam = np.asarray(fsf.requested_poles, dtype=complex)
    scale = np.linalg.norm(a) + np.linalg.norm(b) * np.linalg.norm(k) + np.linalg.norm(lam)
    kappa = np.linalg.norm(x) * np.linalg.norm(np.linalg.inv(x))
    return n ** 3 * _bounds.U * kappa * scale


def assert_poles_placed(m_exact, m_float, m_error, poles, tol):
    """The exact closed loop ``m_exact`` has its eigenvalues within a rigorous radius r of ``poles``, one per pole
    (tests/_bounds.py: eigen_enclosure), r within the first-order placement bound ``tol``; numpy's eigenvalues of
    the double ``m_float`` (formed with the entrywise error ``m_error``) lie within r plus their own first-order
    bound (tests/_bounds.py: eigvals_first_order_bound) of the poles."""
    poles = np.asarray(poles, dtype=complex)
    r, kappa = _bounds.eigen_enclosure(m_exact, poles)
    assert r <= tol
    gaps = np.abs(poles[:, None] - poles[None, :])[~np.eye(len(poles), dtype=bool)]
    assert 2.0 * r < np.min(gaps)  # disjoint discs: a one-to-one matching
    w, eb = _bounds.eigvals_first_order_bound(m_float, m_error)
    for p in poles:
        i = int(np.argmin(np.abs(w - p)))
        assert abs(w[i] - p) <= r + eb[i]
        w, eb = np.delete(w, i), np.delete(eb, i)
    return r, kappa


def deadbeat_observer_gain(a, c):
    """Ackermann's formula for a single output, exactly: L* = a^n O^-1 e_n (O the observability matrix of the
    doubles a, c taken as rationals) puts every eigenvalue of a - L* c at 0, so (a - L* c)^n = 0 exactly
    (Franklin, Powell & Workman 1998, sec. 8.2). Returns L* (object array of Fractions, shape (n, 1))."""
    n = a.shape[0]
    ea, ec = _bounds.exact(a), _bounds.exact(c)
    powers = [_bounds.exact(np.eye(n))]
    for _ in range(n):
        powers.append(powers[-1] @ ea)
    obs = np.vstack([ec @ powers[i] for i in range(n)])
    e_n = _bounds.exact(np.zeros((n, 1)))
    e_n[-1, 0] = Fraction(1)
    return powers[n] @ _bounds.solve(obs, e_n)


def exact_power(m, k):
    out = _bounds.exact(np.eye(m.shape[0]))
    for _ in range(k):
        out = out @ m
    return out


@pytest.mark.parametrize("nx", [2, 3, 4])
def test_deadbeat_observer_converges_in_nx_steps(nx):
    """The double gain L = fl(L*) differs from the exact deadbeat gain by |dL| <= u |L*| (round to nearest), so
    M = A - L C = N0 - dL C with N0 = A - L* C nilpotent, and for k >= n every term of M^k = (N0 - dL C)^k
    holding N0 only vanishes: |M^k| <= (|N0| + u |L*| |C|)^k - |N0|^k entrywise (all exact rationals). The
    observer error is then checked against the exact M^k e0 within the rounding bound (B) of tests/_bounds.py."""
    gen = testing.rng(1110 + nx)
    a, b, c = random_plant(gen, nx, 1, 1)
    l_star = deadbeat_observer_gain(a, c)
    l_ = _bounds.to_float(l_star)
    ea, ec = _bounds.exact(a), _bounds.exact(c)
    n0 = ea - l_star @ ec
    assert np.all(exact_power(n0, nx) == 0)  # Ackermann's gain is deadbeat, exactly
    m = ea - _bounds.exact(l_) @ ec
    u = Fraction(1, 2 ** 53)
    abs_n0 = np.abs(n0)
    grown = abs_n0 + u * np.abs(l_star) @ np.abs(ec)
    defect = [exact_power(grown, i) - exact_power(abs_n0, i) for i in range(nx + 4)]
    assert np.all(np.abs(exact_power(m, nx)) <= defect[nx])
    fb = StateFeedback(a, b, c, gen.normal(size=(1, nx)), l_, u_min=-2.0, u_max=2.0)
    x = gen.normal(size=nx)  # the plant's state, unknown to the observer (x_hat = 0)
    rec = _bounds.LinearRecursion(m, x - fb.x_hat)
    e0 = _bounds.exact(np.abs(x - fb.x_hat))
    errs = [np.max(np.abs(x - fb.x_hat))]
    for i in range(1, nx + 4):
        y, xh = c @ x, fb.x_hat.copy()
        u_ = fb.step(y, gen.normal(size=nx), gen.normal(size=1))
        dy = _bounds.gamma(nx) * _bounds.sum_of_products((c, x))
        rho = plant_rounding(a, b, x, u_) + _bounds.sum_of_products((l_, dy)) + observer_rounding(a, b, c, l_, xh, u_, y)
        x = a @ x + b @ u_  # the plant gets the same (clamped) input
        exact, bound = rec.step(rho)
        got = x - fb.x_hat
        bound = bound + _bounds.gamma(1) * np.abs(got)
        assert np.all(_bounds.abs_diff(got, exact) <= bound)
        errs.append(np.max(np.abs(got)))
        if i >= nx:  # converged: the nilpotency defect of the double gain plus the rounding of the loop
            assert np.all(np.abs(got) <= _bounds.up(defect[i] @ e0) + bound)
    assert errs[0] > 0.1 and errs[nx - 1] > 1e-6  # not converged before NX steps


def test_observer_error_obeys_a_minus_lc_whatever_the_input():
    gen = testing.rng(1120)
    a, b, c = random_plant(gen, 4, 2, 2)
    l_ = place_poles(a.T, c.T, [0.5, 0.4, 0.3, 0.2]).gain_matrix.T
    fb = StateFeedback(a, b, c, gen.normal(size=(2, 4)), l_, u_min=-0.3, u_max=0.3)  # saturating often
    x = gen.normal(size=4)
    # exact (A - L C)^k e0 and the bound (B) of tests/_bounds.py: the same u enters plant and observer, so
    # e(k+1) = (A - L C) e(k) + dx - dxh - L dy with the roundings of the plant, the observer and y = C x
    rec = _bounds.LinearRecursion(_bounds.exact(a) - _bounds.exact(l_) @ _bounds.exact(c), x - fb.x_hat)
    for _ in range(1, 30):
        y, xh = c @ x, fb.x_hat.copy()
        u = fb.step(y, gen.normal(size=4), gen.normal(size=2))
        dy = _bounds.gamma(4) * _bounds.sum_of_products((c, x))
        rho = plant_rounding(a, b, x, u) + _bounds.sum_of_products((l_, dy)) + observer_rounding(a, b, c, l_, xh, u, y)
        x = a @ x + b @ u
        exact, bound = rec.step(rho)
        got = x - fb.x_hat
        assert np.all(_bounds.abs_diff(got, exact) <= bound + _bounds.gamma(1) * np.abs(got))


def test_place_poles_gain_gives_the_closed_loop_poles():
    gen = testing.rng(1130)
    a, b, c = random_plant(gen, 4, 1, 1)
    poles = np.array([0.6, 0.5, 0.3 + 0.2j, 0.3 - 0.2j])
    fsf = place_poles(a, b, poles)
    k = fsf.gain_matrix
    # the exact A - B K of the double gain, and the double a - b @ k (one product and one subtraction per entry)
    m_exact = _bounds.exact(a) - _bounds.exact(b) @ _bounds.exact(k)
    r, kappa = assert_poles_placed(m_exact, a - b @ k, _bounds.gamma(2) * (np.abs(a) + np.abs(b) @ np.abs(k)),
                                   [0.3 + 0.2j, 0.3 - 0.2j, 0.6, 0.5], placement_tolerance(a, b, k, fsf))
    fb = StateFeedback(a, b, c, k, np.zeros((4, 1)))
    x0 = gen.normal(size=4)
    x = x0.copy()
    traj = [x]
    for _ in range(40):
        u = fb.step_state(x, np.zeros(4), 0.0)
        x = a @ x + b @ u
        traj.append(x)
    # exact (A - B K)^i x0 and the bound (B): x(i+1) = (A - B K) x(i) + B du + dx, u = fl(-K x) with
    # |du| <= gamma(n) |K| |x| and dx the plant's rounding
    rec = _bounds.LinearRecursion(_bounds.exact(a) - _bounds.exact(b) @ _bounds.exact(k), x0)
    for i in range(1, len(traj)):
        xi = traj[i - 1]
        u = -k @ xi
        du = _bounds.gamma(4) * _bounds.sum_of_products((k, xi))
        rho = plant_rounding(a, b, xi, u) + _bounds.sum_of_products((b, du))
        exact, bound = rec.step(rho)
        assert np.all(_bounds.abs_diff(traj[i], exact) <= bound)
    # the slowest pole sets the decay: ||(A - B K)^40 x0||_2 <= kappa (0.6 + r)^40 ||x0||_2 (eigen_enclosure's
    # exact similarity), and the computed x(40) is within the rounding bound of it
    assert np.linalg.norm(traj[40]) <= kappa * (0.6 + r) ** 40 * np.linalg.norm(x0) + np.linalg.norm(bound)


def test_separation_observer_form_has_the_poles_of_a_minus_bk_and_a_minus_lc():
    gen = testing.rng(1140)
    a, b, c = random_plant(gen, 3, 1, 1)
    k = place_poles(a, b, [0.5, 0.4, 0.3]).gain_matrix
    l_ = place_poles(a.T, c.T, [0.2, 0.1, 0.05]).gain_matrix.T
    fb = StateFeedback(a, b, c, k, l_)
    # (x, x_hat)(k+1) = M (x, x_hat)(k) with u = -K x_hat, y = C x
    m = np.block([[a, -b @ k], [l_ @ c, a - b @ k - l_ @ c]])
    ea, eb, ec, ek, el = (_bounds.exact(v) for v in (a, b, c, k, l_))
    m_exact = np.block([[ea, -eb @ ek], [el @ ec, ea - eb @ ek - el @ ec]])
    # separation, exactly: with T = [[I, 0], [I, -I]] (T^-1 = T), T M T = [[A - B K, B K], [0, A - L C]]
    t = _bounds.exact(np.block([[np.eye(3), np.zeros((3, 3))], [np.eye(3), -np.eye(3)]]))
    z = _bounds.exact(np.zeros((3, 3)))
    assert np.all(t @ m_exact @ t == np.block([[ea - eb @ ek, eb @ ek], [z, ea - el @ ec]]))
    # each block's exact eigenvalues within the first-order placement bound of its poles, and numpy's eigenvalues
    # of the double M (entries: at most two products and two subtractions) within those radii plus their own bound
    fk, fl = place_poles(a, b, [0.5, 0.4, 0.3]), place_poles(a.T, c.T, [0.2, 0.1, 0.05])
    rk, _ = _bounds.eigen_enclosure(ea - eb @ ek, [0.5, 0.4, 0.3])
    rl, _ = _bounds.eigen_enclosure(ea - el @ ec, [0.2, 0.1, 0.05])
    assert rk <= placement_tolerance(a, b, k, fk) and rl <= placement_tolerance(a.T, c.T, l_.T, fl)
    poles = np.array([0.5, 0.4, 0.3, 0.2, 0.1, 0.05])
    e_m = _bounds.gamma(4) * np.abs(np.block([[a, b @ k], [l_ @ c, a]])) + _bounds.gamma(4) * np.block(
        [[np.zeros((3, 3)), np.zeros((3, 3))], [np.zeros((3, 3)), np.abs(b) @ np.abs(k) + np.abs(l_) @ np.abs(c)]])
    w, ebd = _bounds.eigvals_first_order_bound(m, e_m)
    for p in poles:
        i = int(np.argmin(np.abs(w - p)))
        assert abs(w[i] - p) <= max(rk, rl) + ebd[i]
        w, ebd = np.delete(w, i), np.delete(ebd, i)
    z0 = np.concatenate([gen.normal(size=3), np.zeros(3)])
    x = z0[:3].copy()
    # exact M^i z0 (M formed exactly from the doubles a, b, c, K, L) and the bound (B): u = fl(-K x_hat) with
    # |du| <= gamma(n) |K| |x_hat| enters both halves through B, y = fl(C x) through L
    rec = _bounds.LinearRecursion(m_exact, z0)
    for i in range(1, 25):
        y, xh = c @ x, fb.x_hat.copy()
        u = fb.step(y, np.zeros(3), 0.0)
        du = _bounds.gamma(3) * _bounds.sum_of_products((b, _bounds.sum_of_products((k, xh))))
        rho_x = plant_rounding(a, b, x, u) + du
        rho_xh = observer_rounding(a, b, c, l_, xh, u, y) + du \
            + _bounds.gamma(3) * _bounds.sum_of_products((l_, _bounds.sum_of_products((c, x))))
        x = a @ x + b @ u
        exact, bound = rec.step(np.concatenate([rho_x, rho_xh]))
        assert np.all(_bounds.abs_diff(np.concatenate([x, fb.x_hat]), exact) <= bound)


def test_fig8_loop_with_a_command_table_tracks_the_nominal_state():
    """Xu & Meckl Fig. 8 in miniature: u_ff and x_ref from a table, the plant the design model with a wrong start;
    the tracking error x - x_ref decays as (A - B K)^k e(0) (measured states, limits not reached)."""
    gen = testing.rng(1150)
    a, b, c = random_plant(gen, 4, 1, 1)
    k = place_poles(a, b, [0.7, 0.6, 0.5, 0.4]).gain_matrix
    n = 60
    u_ff = np.sin(0.2 * np.arange(n))
    x_ref = np.zeros((n, 4))
    for i in range(n - 1):
        x_ref[i + 1] = a @ x_ref[i] + b[:, 0] * u_ff[i]
    table = CommandTable(np.column_stack([u_ff, x_ref]), dt=1e-3)
    fb = StateFeedback(a, b, c, k, np.zeros((4, 1)), u_min=-50.0, u_max=50.0)
    e0 = gen.normal(size=4) * 0.1
    x = x_ref[0] + e0  # x_ref[0] = 0: exactly e0
    # exact (A - B K)^i e0 and the bound (B) of tests/_bounds.py: e(i+1) = (A - B K) e(i) + B du + dx - dr with
    # u = fl(u_ff - K (x - x_ref)), |du| <= gamma(n + 2) (|u_ff| + |K| |x - x_ref|), dx and dr the roundings of
    # the plant and of the reference trajectory (x_ref(i+1) = A x_ref(i) + B u_ff(i))
    rec = _bounds.LinearRecursion(_bounds.exact(a) - _bounds.exact(b) @ _bounds.exact(k), e0)
    exact, bound = rec.z, np.zeros(4)
    for i in range(n):
        row = table.step()
        assert np.all(_bounds.abs_diff(x, exact + _bounds.exact(row[1:])) <= bound)
        u = fb.step_state(x, row[1:], row[:1])
        du = _bounds.gamma(6) * (np.abs(row[:1]) + _bounds.sum_of_products((k, x - row[1:])))
        rho = (plant_rounding(a, b, x, u) + plant_rounding(a, b, row[1:], row[:1])
               + _bounds.sum_of_products((b, du)))
        x = a @ x + b @ u
        exact, bound = rec.step(rho)
    assert table.done


# -- validation ------------------------------------------------------------------------------------------------------
GOOD = dict(A=A2, B=B2, C=C2, K=[10.0, 5.0], L=[0.5, 2.0], u_min=-1.0, u_max=1.0)


@pytest.mark.parametrize("field,over", [
    ("A", dict(A=np.ones((2, 3)))),
    ("A", dict(A=np.ones((2, 2, 2)))),
    ("A", dict(A=np.zeros((0, 0)))),
    ("B", dict(B=np.ones(3))),
    ("B", dict(B=np.ones((3, 1)))),
    ("B", dict(B=np.ones((2, 0)))),
    ("C", dict(C=np.ones(3))),
    ("C", dict(C=np.ones((1, 3)))),
    ("K", dict(K=np.ones(3))),
    ("K", dict(K=np.ones((2, 2)))),  # NU = 1
    ("L", dict(L=np.ones(3))),
    ("L", dict(L=np.ones((2, 2)))),  # NY = 1
    ("B", dict(A=np.eye(3))),  # the later matrix is named: A fixes NX = 3, B has 2 rows
    ("A", dict(A=2.0)),  # A is always 2-D
    ("A", dict(A=[1.0, 2.0])),
    ("B", dict(B=2.0)),  # scalars are not 1 x 1 matrices
    ("L", dict(L=2.0)),
])
def test_shape_errors_name_the_later_matrix(field, over):
    with pytest.raises(ValueError, match=rf"^{field}:"):
        StateFeedback(**dict(GOOD, **over))


@pytest.mark.parametrize("name", ["A", "B", "C", "K", "L"])
@pytest.mark.parametrize("bad,status", [(NAN, "NotFinite"), (INF, "NotFinite"), (-INF, "NotFinite"),
                                        (np.nextafter(BOUND, INF), "OutOfRange"), (-1e300, "OutOfRange")])
def test_bad_entries_name_the_matrix(name, bad, status):
    m = np.array(StateFeedback(**GOOD).config[name])
    m.flat[-1] = bad
    with pytest.raises(ConfigError, match=rf"^{name}:") as exc:
        StateFeedback(**dict(GOOD, **{name: m}))
    assert (exc.value.field, exc.value.status) == (name, status)


def test_bound_itself_is_accepted_and_is_sqrt_max_over_64():
    assert BOUND == math.sqrt(sys.float_info.max) / 64.0 == StateFeedback(**GOOD).bound
    StateFeedback(**dict(GOOD, K=[BOUND, -BOUND]))


def test_entries_are_checked_in_field_order():
    with pytest.raises(ConfigError, match=r"^B:"):
        StateFeedback(**dict(GOOD, B=[NAN, 0.0], C=[INF, 0.0], u_min=2.0))


@pytest.mark.parametrize("lo,hi,field,status", [
    (1.0, 1.0, "u_min", "NotOrdered"), (2.0, -2.0, "u_min", "NotOrdered"), (MAX, -MAX, "u_min", "NotOrdered"),
    (NAN, 1.0, "u_min", "NotFinite"), (-1.0, NAN, "u_max", "NotFinite"), (INF, INF, "u_min", "NotFinite"),
    (-INF, 1.0, "u_min", "NotFinite"), (-1.0, INF, "u_max", "NotFinite"), (-INF, -INF, "u_min", "NotFinite"),
])
def test_bad_limits_name_their_side(lo, hi, field, status):
    with pytest.raises(ConfigError, match=rf"^{field}:") as exc:
        StateFeedback(**dict(GOOD, u_min=lo, u_max=hi))
    assert (exc.value.field, exc.value.status) == (field, status)


@pytest.mark.parametrize("name", ["A", "B", "C", "K", "L", "u_min", "u_max"])
@pytest.mark.parametrize("odd", [None, True, "1", b"\x01", 1 + 0j])
def test_type_errors_name_the_field(name, odd):
    if name.startswith("u_"):
        with pytest.raises(TypeError, match=rf"^{name}:"):
            StateFeedback(**dict(GOOD, **{name: [0.0, 1.0]}))  # the limits are scalars
    with pytest.raises(TypeError, match=rf"^{name}:"):
        StateFeedback(**dict(GOOD, **{name: odd}))


def test_the_widest_limit_and_the_rest_value():
    c = StateFeedback(**dict(GOOD, u_min=2.0, u_max=MAX))
    np.testing.assert_array_equal(c.u, [2.0])  # clamp(0, 2, MAX)
    assert c.step(NAN, [0.0, 0.0], 0.0)[0] == 2.0  # the held rest value before the first good step
    assert c.fault and c.fault_count == 1


# -- faults ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("which", [0, 1, 2])
@pytest.mark.parametrize("bad", [NAN, INF, -INF, np.nextafter(BOUND, INF), -1e200])
def test_a_bad_input_holds_and_leaves_the_state(which, bad):
    c = double_integrator()
    c.step(0.3, [0.0, 0.0], 0.0)
    c.step(0.4, [0.1, 0.0], 0.2)
    x_before, u_before = c.x_hat, c.u
    args = [np.array([0.5]), np.array([0.1, 0.2]), np.array([0.3])]
    args[which][-1] = bad
    out = c.step(*args)
    np.testing.assert_array_equal(out, u_before)
    np.testing.assert_array_equal(c.x_hat, x_before)
    assert c.fault and c.fault_count == 1 and c.k == 2
    # the next good input resumes as if the bad step never happened
    twin = double_integrator()
    twin.step(0.3, [0.0, 0.0], 0.0)
    twin.step(0.4, [0.1, 0.0], 0.2)
    np.testing.assert_array_equal(c.step(0.5, [0.1, 0.2], 0.3), twin.step(0.5, [0.1, 0.2], 0.3))
    assert not c.fault and c.fault_count == 1 and c.k == 3
    np.testing.assert_array_equal(c.x_hat, twin.x_hat)


def test_inputs_at_the_bound_are_accepted():
    c = double_integrator(L=[0.0, 0.0], K=[0.0, 0.0])
    out = c.step(BOUND, [BOUND, -BOUND], BOUND)  # u = clamp(BOUND) = 1, x_next = B
    assert out[0] == 1.0 and not c.fault
    np.testing.assert_allclose(c.x_hat, B2, rtol=1e-15)


def test_a_state_leaving_the_bound_is_a_fault():
    # L = 1e100, innovation 1e60: x_next = 1e160 > BOUND (~2.1e152) although every input is moderate
    c = double_integrator(L=[1e100, 0.0])
    c.step(0.1, [0.0, 0.0], 0.0)
    x_before, u_before = c.x_hat, c.u
    assert c.step(1e60, [0.0, 0.0], 0.0)[0] == u_before[0]
    assert c.fault and c.fault_count == 1 and c.k == 1
    np.testing.assert_array_equal(c.x_hat, x_before)
    # overflow to inf in x_next (B u with unbounded limits): a fault as well, and the output stays finite
    d = StateFeedback(A2, [BOUND, 0.0], C2, [BOUND, 0.0], [0.0, 0.0])
    d.reset([-BOUND, 0.0])
    out = d.step(0.0, [BOUND, 0.0], 0.0)  # u = 2 BOUND^2 (finite); B u = 2 BOUND^3 = inf
    assert d.fault and np.all(np.isfinite(out)) and out[0] == 0.0


def test_step_state_faults_on_inputs_only():
    c = double_integrator(K=[BOUND, BOUND], u_min=-MAX, u_max=MAX)
    out = c.step_state([BOUND, BOUND], [-BOUND, -BOUND], 0.0)  # u = -4 BOUND^2, finite: committed
    assert not c.fault and out[0] == -4.0 * BOUND * BOUND and c.k == 1
    c.step_state([NAN, 0.0], [0.0, 0.0], 0.0)
    assert c.fault and c.fault_count == 1 and c.k == 1
    np.testing.assert_array_equal(c.u, out)
    np.testing.assert_array_equal(c.x_hat, [BOUND, BOUND])


def test_fault_count_saturates():
    c = double_integrator()
    c._fault_count = COUNT_MAX - 1  # a state reached after 2^32 - 2 faults
    c.step(NAN, [0.0, 0.0], 0.0)
    c.step(NAN, [0.0, 0.0], 0.0)
    assert c.fault_count == COUNT_MAX


def test_outputs_stay_finite_and_inside_the_limits_under_poisoned_inputs():
    gen = testing.rng(1160)
    a, b, cm = random_plant(gen, 4, 1, 1)
    k = place_poles(a, b, [0.5, 0.4, 0.3, 0.2]).gain_matrix
    l_ = place_poles(a.T, cm.T, [0.3, 0.2, 0.1, 0.0]).gain_matrix.T
    c = StateFeedback(a, b, cm, k, l_, u_min=-1.5, u_max=0.5)
    faults = 0
    for i in range(2000):
        y, r, f = gen.normal(size=1), gen.normal(size=4), gen.normal(size=1)
        if gen.random() < 0.05:
            [y, r, f][int(gen.integers(0, 3))][0] = float(gen.choice([NAN, INF, -INF, 1e300]))
            faults += 1
            out = c.step(y, r, f)
            assert c.fault
        else:
            out = c.step(y, r, f)
            assert not c.fault
        assert np.all(np.isfinite(out)) and -1.5 <= out[0] <= 0.5
        assert c.fault_count == faults


# -- reset -----------------------------------------------------------------------------------------------------------
def test_reset_restores_the_initial_state():
    c = double_integrator()
    first = [c.step(y, [0.0, 0.1], 0.0) for y in (0.1, NAN, 0.3)]
    assert c.fault_count == 1
    c.reset()
    assert c.k == 0 and not c.fault and c.fault_count == 0
    np.testing.assert_array_equal(c.x_hat, [0.0, 0.0])
    np.testing.assert_array_equal(c.u, [0.0])
    again = [c.step(y, [0.0, 0.1], 0.0) for y in (0.1, NAN, 0.3)]
    np.testing.assert_array_equal(np.array(first), np.array(again))
    c.reset([0.25, -0.5])
    np.testing.assert_array_equal(c.x_hat, [0.25, -0.5])


@pytest.mark.parametrize("x0,err", [([1.0], ValueError), ([1.0, 2.0, 3.0], ValueError), ([NAN, 0.0], ValueError),
                                    ([0.0, -INF], ValueError), ([np.nextafter(BOUND, INF), 0.0], ValueError),
                                    ("ab", TypeError), ([True, False], TypeError), ([1j, 0.0], TypeError)])
def test_reset_rejects_a_bad_x0_naming_it(x0, err):
    c = double_integrator()
    c.step(0.3, [0.0, 0.0], 0.0)
    before = c.x_hat
    with pytest.raises(err, match=r"^x0:"):
        c.reset(x0)
    np.testing.assert_array_equal(c.x_hat, before)
    assert c.k == 1


def test_step_shapes_name_the_argument():
    c = double_integrator()
    with pytest.raises(ValueError, match=r"^y:"):
        c.step([0.1, 0.2], [0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match=r"^x_ref:"):
        c.step(0.1, [0.0], 0.0)
    with pytest.raises(ValueError, match=r"^u_ff:"):
        c.step(0.1, [0.0, 0.0], [0.0, 1.0])
    with pytest.raises(ValueError, match=r"^x:"):
        c.step_state([0.0], [0.0, 0.0], 0.0)
