"""Rotating hub-beam plant (Jalili & Olgac 1998, Appendices A/B)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexctl.papers.plants._lti import zoh
from flexctl.papers.plants.hub_beam import HubBeam, clamped_free_eigenvalues
from flexctl.sim import run_linear

import _bounds as bounds

DT = 1e-3


@pytest.fixture(scope="module")
def plant():
    return HubBeam()


def gauss(a: float, b: float, pieces: int = 40, order: int = 40):
    """Composite Gauss-Legendre nodes and weights on [a, b]."""
    xg, wg = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(a, b, pieces + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[:-1] + edges[1:])
    x = (mid[:, None] + half[:, None] * xg).ravel()
    w = (half[:, None] * wg).ravel()
    return x, w


# ---------------------------------------------------------------- modes


def test_clamped_free_roots():
    z = clamped_free_eigenvalues(12)
    # Published values (Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1).
    np.testing.assert_allclose(z[:4], [1.875104069, 4.694091133, 7.854757438, 10.99554073], rtol=1e-9)
    assert np.all(np.abs(np.cos(z) * np.cosh(z) + 1.0) < 1e-12 * np.cosh(z))
    assert np.all(np.diff(z) > 0)
    # For high modes cos z -> 0, z -> (2j - 1) pi / 2.
    assert abs(z[-1] - 23 * math.pi / 2) < 1e-9


def test_mode_shapes_orthonormal_and_boundary_conditions():
    p = HubBeam(n_modes=8)
    x, w = gauss(0.0, p.L)
    phi = p.mode_shapes(x)
    gram = phi.T @ (w[:, None] * phi)
    np.testing.assert_allclose(gram, np.eye(8), atol=1e-8)
    # Clamped at the hub: phi(0) = phi'(0) = 0; free tip: phi''(L) = phi'''(L) = 0 (relative scale beta^k).
    for k, at in ((0, 0.0), (1, 0.0), (2, p.L), (3, p.L)):
        val = p.mode_shapes(at, derivative=k)
        assert np.all(np.abs(val) < 1e-9 * p.beta**k / math.sqrt(p.L)), (k, val)
    # Each derivative is the finite difference of the one below (scaled by beta^k to compare modes
    # alike); derivative 4 is returned as beta^4 phi, so k = 4 checks the Euler-Bernoulli equation.
    xi = np.linspace(0.05, 0.5, 7)
    eps = 1e-6
    for k in range(1, 5):
        fd = (p.mode_shapes(xi + eps, k - 1) - p.mode_shapes(xi - eps, k - 1)) / (2 * eps)
        np.testing.assert_allclose(fd / p.beta**k, p.mode_shapes(xi, k) / p.beta**k, atol=1e-6)


def test_high_modes_are_numerically_stable():
    p = HubBeam(n_modes=30, substeps=400)
    x, w = gauss(0.0, p.L, pieces=120)
    phi = p.mode_shapes(x)
    np.testing.assert_allclose(phi.T @ (w[:, None] * phi), np.eye(30), atol=1e-8)
    np.testing.assert_allclose(np.abs(p.phi_tip), 2.0 / math.sqrt(p.L), rtol=1e-10)


def test_tip_values_and_sign_convention(plant):
    # (cosh - cos - sigma (sinh - sin)) at the tip is exactly +-2 when cos cosh = -1.
    np.testing.assert_allclose(plant.phi_tip, [2.0, -2.0, 2.0] / np.sqrt(plant.L), rtol=1e-12)
    np.testing.assert_allclose(plant.phi_tip, plant.mode_shapes(plant.L), rtol=0, atol=0)
    assert np.all(plant.mode_shapes(0.0, derivative=2) > 0)


def test_frequencies_quadrature_and_values(plant):
    x, w = gauss(0.0, plant.L)
    d2 = plant.mode_shapes(x, derivative=2)
    ei_over_rho_a = plant.E * plant.area_moment / (plant.rho * plant.area)
    w_quad = np.sqrt(ei_over_rho_a * (w @ (d2 * d2)))  # eq. A7 as a Rayleigh quotient
    np.testing.assert_allclose(w_quad, plant.frequencies, rtol=1e-10)
    np.testing.assert_allclose(plant.frequencies, [12.7, 79.8, 223.0], rtol=1e-2)
    assert np.round(plant.frequencies[:2], 1).tolist() == [12.7, 79.8]
    np.testing.assert_allclose(plant.frequencies / (2 * math.pi), [2.0, 12.7, 35.6], rtol=1.5e-2)


def test_coupling_b_quadrature_and_values(plant):
    x, w = gauss(0.0, plant.L)
    b_quad = ((plant.r0 + x) * w) @ plant.mode_shapes(x)  # eq. A8
    np.testing.assert_allclose(b_quad, plant.b, rtol=1e-10)
    np.testing.assert_allclose(plant.b, [0.287, 0.061, 0.027], rtol=1.5e-2)
    assert np.round(plant.b, 3).tolist() == [0.287, 0.061, 0.027]


def test_inertias(plant):
    assert plant.I_total == pytest.approx(5.777e-3, rel=1e-3)
    assert plant.I_rigid_nominal == pytest.approx(4.075e-3, rel=1e-12)
    rho_a = plant.rho * plant.area
    assert plant.mass_per_length == pytest.approx(rho_a)
    assert rho_a * np.sum(plant.b**2) == pytest.approx(3.66e-3, rel=1e-3)
    assert plant.I_high_frequency == pytest.approx(plant.I_total - rho_a * np.sum(plant.b**2), rel=1e-12)
    assert plant.I_high_frequency == pytest.approx(2.117e-3, rel=1e-3)
    # The table's beam inertia is kept as documentation only.
    assert plant.I_beam_table == 0.1988e-2
    # The width (not legible in the paper) reproduces the area moment exactly.
    assert plant.h * plant.width**3 / 12 == pytest.approx(plant.area_moment, rel=1e-4)


def test_high_frequency_inertia_tends_to_hub_inertia():
    # Bessel: sum b_j^2 <= int (r0 + x)^2 dx, equality in the limit (the modes are complete), so
    # I_high_frequency decreases with n_modes towards I_hub from above.
    vals = [HubBeam(n_modes=n, substeps=2000).I_high_frequency for n in (1, 3, 10, 40)]
    assert all(a > b for a, b in zip(vals, vals[1:]))
    assert all(val > 0.2087e-2 for val in vals)
    assert vals[-1] == pytest.approx(0.2087e-2, rel=2e-3)


# ---------------------------------------------------------------- linearisation


def test_linearize_is_the_jacobian_at_rest(plant):
    a, b = plant.linearize()
    ns = plant.n_states
    assert a.shape == (ns, ns) and b.shape == (ns, 1)
    x0 = np.zeros(ns)
    jac = np.empty((ns, ns))
    eps = 1e-6
    for i in range(ns):
        e = np.zeros(ns)
        e[i] = eps
        jac[:, i] = (plant.derivatives(x0 + e, 0.0) - plant.derivatives(x0 - e, 0.0)) / (2 * eps)
    np.testing.assert_allclose(jac, a, rtol=1e-7, atol=1e-6)
    jb = (plant.derivatives(x0, 1e-3) - plant.derivatives(x0, -1e-3)) / 2e-3
    np.testing.assert_allclose(jb, b[:, 0], rtol=1e-10)
    # A torque step first sees the high-frequency inertia.
    assert b[plant.n_modes + 1, 0] == pytest.approx(1.0 / plant.I_high_frequency)


def assert_state_matrix_has_the_modes(plant, wn):
    """eig(A) of :meth:`linearize` at +-i W_j, W_j = ``wn`` of :meth:`linear_modes`, within a derived bound.

    A = [[0, I], [G, 0]] (no damping) with G's first column zero (theta is cyclic): its eigenvalues are the
    square roots of G's, {0, 0} and +-sqrt(mu_j) for the eigenvalues mu_j of the q block G_qq = A[n+2:, 1:n+1].
    The model G* = -(I + b b^T / c0*) diag(w^2), c0* = I_t / (rho A) - b.b exactly, is the q block of -M^-1 K for
    the pencil (K, M) of linear_modes (the Schur complement of M's first entry), so its eigenvalues are -W_j^2
    exactly. Then (tests/_bounds.py: eigvals_at_poles, with the targets -fl(wn^2)):

    * G_qq against G*: c0 = fl(fl(I_t - fl(rho fl(b.b))) / rho) is within gamma(6) (I_t / rho + b.b) of c0*, and
      the entry fl(-w_j^2 delta_ij - fl(b_i fl(fl(b_j w_j^2) / c0))) rounds 4 times (Higham 2002, Lemma 3.1);
    * wn^2 against W^2: LAPACK's xSYGV (Cholesky reduction) has eigenvalue errors of order
      u ||K||_2 ||M^-1||_2 (Golub & Van Loan 2013, sec. 8.7.2; n^2 u with the modest constant, as in the LAPACK
      Users' Guide bounds), the rounded M[0, 0] = fl(I_t / rho) moves lambda by at most
      lambda u M[0, 0] ||M^-1||_2 (lambda = x^T K x with x^T M x = 1), and fl(fl(sqrt(lambda))^2) rounds 3 times;
    * each mu_j real (a disc about a real target holding one eigenvalue of a real matrix) and negative, so A has
      exactly +-i sqrt(-mu_j), and |sqrt(-mu_j) - wn_j| <= (r + u wn_j^2) / wn_j (r the enclosure radius);
    * the computed eigenvalues of A within eigvals_first_order_bound of A's exact ones.
    """
    n = plant.n_modes
    a = plant.linearize()[0]
    g_qq = a[n + 2 :, 1 : n + 1]
    b, w2, c0 = np.asarray(plant.b), np.asarray(plant._w2), plant._c0
    it = plant.I_total / plant.mass_per_length
    dc0 = bounds.gamma(6) * (it + float(b @ b))
    outer = np.abs(np.outer(b, b * w2))
    forming = bounds.gamma(4) * (np.diag(w2) + outer / c0) + outer * dc0 / (c0 * (c0 - dc0))
    m = np.eye(n + 1)
    m[0, 0] = it
    m[0, 1:] = m[1:, 0] = b
    m_inv = np.linalg.norm(np.linalg.inv(m), 2)
    lam2 = wn * wn
    pole_error = ((n + 1) ** 2 * bounds.U * np.linalg.norm(w2) * m_inv + lam2 * bounds.U * it * m_inv
                  + bounds.gamma(3) * lam2)
    _, _, r, _ = bounds.eigvals_at_poles(g_qq, np.linalg.norm(forming), -lam2, pole_error)
    assert np.all(r + bounds.U * lam2 < lam2)  # every mu_j < 0
    w_tol = (r + bounds.U * lam2) / wn
    lam, fb = bounds.eigvals_first_order_bound(a, np.zeros_like(a))
    for j in range(n):
        for sign in (1.0, -1.0):
            i = int(np.argmin(np.abs(lam - sign * 1j * wn[j])))
            assert abs(lam[i] - sign * 1j * wn[j]) <= fb[i] + w_tol[j]


def test_linear_modes_secular_equation_and_interlacing(plant):
    wn, zeta = plant.linear_modes()
    w = plant.frequencies
    assert wn.shape == (3,) and np.all(np.diff(wn) > 0)
    np.testing.assert_array_equal(zeta, 0.0)
    # Free hub: I_t/(rho A) + sum b_j^2 W^2/(w_j^2 - W^2) = 0 (eliminate q from the linearised A5/A6).
    it = plant.I_total / plant.mass_per_length
    for om in wn:
        terms = plant.b**2 * om**2 / (w**2 - om**2)
        assert abs(it + terms.sum()) < 1e-9 * np.abs(terms).max()
    # Rayleigh separation: freeing the hub raises every flexible frequency but not past the next
    # clamped one: w_j < W_j < w_{j+1}.
    assert np.all(wn > w)
    assert np.all(wn[:-1] < w[1:])
    np.testing.assert_allclose(wn, [20.128, 82.757, 224.996], rtol=1e-4)
    # The state matrix has the rigid double zero and +-i W.
    lam = np.linalg.eigvals(plant.linearize()[0])
    assert_state_matrix_has_the_modes(plant, wn)
    assert np.sum(np.abs(lam) < 1e-6) == 2
    assert np.all(np.abs(lam.real) < 1e-9)


def test_discretize_is_zoh_of_linearization(plant):
    ad, bd = plant.discretize(DT)
    a, b = plant.linearize()
    ad2, bd2 = zoh(a, b, DT)
    np.testing.assert_array_equal(ad, ad2)
    np.testing.assert_array_equal(bd, bd2)


def test_nonlinear_matches_linear_for_tiny_torque(plant):
    shape = np.r_[np.ones(150), -np.ones(150), np.zeros(700)]

    def rel_err(torque):
        xn = plant.simulate(torque * shape, DT)
        xl = run_linear(plant, torque * shape, DT)
        state = np.max(np.abs(xn - xl), axis=0) / np.max(np.abs(xl), axis=0)
        tip = np.max(np.abs(plant.tip_deflection(xn) - plant.tip_deflection(xl))) / np.max(
            np.abs(plant.tip_deflection(xl))
        )
        return state.max(), tip

    state_small, tip_small = rel_err(1e-5)
    assert state_small < 1e-6
    assert tip_small < 1e-7
    # The difference is the cubic terms of A5/A6: it grows like the amplitude squared.
    _, tip_mid = rel_err(1e-3)
    _, tip_big = rel_err(1e-2)
    assert tip_big > 1e-3
    assert 50.0 < tip_big / tip_mid < 200.0


# ---------------------------------------------------------------- nonlinear model


def deflected_state(plant):
    x0 = np.zeros(plant.n_states)
    x0[1 : plant.n_modes + 1] = [0.01, -0.002, 0.0005][: plant.n_modes]
    x0[plant.n_modes + 1] = 2.0  # hub spinning (well below w_1), so the nonlinear terms act
    x0[plant.n_modes + 2] = 0.3
    return x0


def elimination_bound(plant, xi, torque, m, rhs, got):
    """Entrywise bound on |(theta'', q'') of plant.derivatives - x*|, x* the exact solution of the test's double
    bordered system (m, rhs) of A5/A6 (Higham 2002, sec. 2.2 and 3.1, first order in u).

    x* is the exact Schur-complement elimination of (m, rhs): theta''* = (rhs_0 - b.rhs_q) / (m_00 - b.b),
    q''* = rhs_q - b theta''*. The plant evaluates theta'' = num / den with num = T1 - T2 + T3 (T1 = tau / (rho A),
    T2 = 2 theta' q.q', T3 = sum b_i (w_i^2 - theta'^2) q_i) and den = c0 + q.q. Against the exact real
    values N and D = I_t / (rho A) - b.b + q.q, each of num and rhs_0 - b.rhs_q is within gamma(n + 6)
    (|T1| + |T2| + S3), S3 = sum |b_i q_i| (w_i^2 + theta'^2) (at most n + 6 roundings on each term's path: the dot
    products, theta'^2, the differences, the products and the sums); den is within gamma(6) (I_t / rho + b.b) (c0)
    + gamma(n) q.q + u (c0 + q.q), m_00 - b.b within u I_t / rho + gamma(n) q.q + u m_00. Exactly,
    a / b - c / d = (a - c) / b + (c / d) (d - b) / b, and the plant's quotient rounds once more. The plant's
    (theta'^2 - w^2) q_i is rhs_i exactly (fl(x - y) = -fl(y - x)), so q'' = fl(rhs_i - fl(b_i theta'')) differs
    from q''* by |b_i| |d theta''| + gamma(2) (|rhs_i| + |b_i theta''|).
    """
    n = plant.n_modes
    q, thd, qd = xi[1 : n + 1], xi[n + 1], xi[n + 2 :]
    b, w2, c0 = np.abs(plant.b), plant._w2, plant._c0
    it = plant.I_total / plant.mass_per_length
    t1, t2 = abs(torque / plant.mass_per_length), 2.0 * abs(thd) * float(np.abs(q) @ np.abs(qd))
    s3 = float(np.sum(b * np.abs(q) * (w2 + thd * thd)))
    d_num = 2.0 * bounds.gamma(n + 6) * (t1 + t2 + s3)
    qq = float(q @ q)
    d_den = (bounds.gamma(6) * (it + float(b @ b)) + bounds.gamma(n) * qq + bounds.U * (c0 + qq)
             + bounds.U * it + bounds.gamma(n) * qq + bounds.U * m[0, 0])
    den = c0 + qq
    thdd_star = abs(got[0]) * (1.0 + 2.0 * bounds.U)  # |theta''*| to first order
    d_thdd = (d_num + thdd_star * d_den) / den + bounds.U * abs(got[0])
    out = np.empty(n + 1)
    out[0] = d_thdd
    out[1:] = b * d_thdd + bounds.gamma(2) * (np.abs(rhs[1:]) + b * abs(got[0]))
    return bounds.inflate(out, 16)


def test_derivatives_solve_the_lagrange_equations(plant):
    rng = np.random.default_rng(1)
    n = plant.n_modes
    x = rng.normal(scale=[0.3, 0.01, 0.003, 0.001, 3.0, 0.2, 0.1, 0.05], size=(4, 5, 8))
    torque = rng.normal(size=(4, 5))
    d = plant.derivatives(x, torque)
    assert d.shape == x.shape
    np.testing.assert_array_equal(d[..., : n + 1], x[..., n + 1 :])
    q, thd, qd = x[..., 1 : n + 1], x[..., n + 1], x[..., n + 2 :]
    thdd, qdd = d[..., n + 1], d[..., n + 2 :]
    rho_a = plant.mass_per_length
    # A5 and A6 residuals (the full bordered system, not the eliminated form).
    r5 = qdd + (plant.frequencies**2 - thd[..., None] ** 2) * q + plant.b * thdd[..., None]
    r6 = (
        (plant.I_total / rho_a + np.sum(q * q, -1)) * thdd
        + 2 * thd * np.sum(q * qd, -1)
        + qdd @ plant.b
        - torque / rho_a
    )
    assert np.abs(r5).max() < 1e-9 * np.abs(qdd).max()
    assert np.abs(r6).max() < 1e-9 * np.abs(torque / rho_a).max()
    # Same as a generic linear solve of the (n+1)x(n+1) system: both against the exact solution x* of the double
    # (m, rhs) (rational arithmetic), numpy's solve within the bound of Higham 2002, Thm. 9.4 / 7.2
    # (tests/_bounds.py: solve_error_bound), the plant's elimination within elimination_bound.
    for idx in np.ndindex(4, 5):
        xi = x[idx]
        m = np.eye(n + 1)
        m[0, 0] = plant.I_total / rho_a + xi[1 : n + 1] @ xi[1 : n + 1]
        m[0, 1:] = m[1:, 0] = plant.b
        rhs = np.concatenate(
            (
                [torque[idx] / rho_a - 2 * xi[n + 1] * (xi[1 : n + 1] @ xi[n + 2 :])],
                -(plant.frequencies**2 - xi[n + 1] ** 2) * xi[1 : n + 1],
            )
        )
        x_exact = bounds.solve(bounds.exact(m), bounds.exact(rhs))
        x_hat = np.linalg.solve(m, rhs)
        assert np.all(bounds.abs_diff(x_hat, x_exact) <= bounds.solve_error_bound(m, x_hat))
        assert np.all(bounds.abs_diff(d[idx][n + 1 :], x_exact) <= elimination_bound(plant, xi, torque[idx], m, rhs,
                                                                                      d[idx][n + 1 :]))
    np.testing.assert_allclose(plant.hub_acceleration(x, torque), thdd, rtol=1e-14)


def test_step_is_rk4_of_derivatives():
    p = HubBeam(substeps=1)
    x = deflected_state(p)
    h = 2e-3
    k1 = p.derivatives(x, 0.4)
    k2 = p.derivatives(x + h / 2 * k1, 0.4)
    k3 = p.derivatives(x + h / 2 * k2, 0.4)
    k4 = p.derivatives(x + h * k3, 0.4)
    np.testing.assert_allclose(p.step(x, 0.4, h), x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), rtol=1e-13, atol=1e-15)


def test_substeps_converge_at_fourth_order():
    x = deflected_state(HubBeam())
    torque = 0.2 * np.sin(np.arange(200) * 0.05)
    ref = HubBeam(substeps=64).simulate(torque, DT, x)[-1]
    e4 = np.abs(HubBeam(substeps=4).simulate(torque, DT, x)[-1] - ref).max()
    e8 = np.abs(HubBeam(substeps=8).simulate(torque, DT, x)[-1] - ref).max()
    assert 12.0 < e4 / e8 < 20.0  # 2^4 = 16


def test_energy_and_angular_momentum_conserved_unforced(plant):
    x0 = deflected_state(plant)
    assert abs(plant.tip_deflection(x0)) > 0.02
    s = plant.simulate(np.zeros(2000), DT, x0)
    e = plant.energy(s)
    hm = plant.angular_momentum(s)
    assert np.abs(e - e[0]).max() < 1e-6 * e[0]
    assert np.abs(hm - hm[0]).max() < 1e-9 * abs(hm[0])
    # Not trivially constant pieces: energy moves between hub and beam.
    hub_ke = 0.5 * plant.I_total * plant.hub_rate(s) ** 2
    assert hub_ke.max() - hub_ke.min() > 1e-3 * e[0]


def test_work_and_impulse_balance_forced(plant):
    # With T held on each step: H' = T gives H_N - H_0 = sum T_k dt, and E' = T theta' gives
    # E_{k+1} - E_k = T_k (theta_{k+1} - theta_k).
    rng = np.random.default_rng(7)
    torque = rng.uniform(-0.3, 0.3, size=1500)
    s = plant.simulate(torque, DT, deflected_state(plant))
    hm, e, th = plant.angular_momentum(s), plant.energy(s), plant.hub_angle(s)
    np.testing.assert_allclose(np.diff(hm), torque * DT, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(np.diff(e), torque * np.diff(th), rtol=1e-6, atol=1e-9 * e.max())


@pytest.mark.slow  # 3300 steps of the integrator through a Python callback (the plant's other tests stay fast)
def test_simulate_closed_loop_matches_open_loop(plant):
    seen = []

    def pd(k, state):
        seen.append(k)
        state[:] = 1e9  # must not corrupt the plant: the controller gets a copy
        return 0.0 if k == 0 else math.sin(0.01 * k)

    states, torques = plant.simulate_closed_loop(pd, 300, DT)
    assert states.shape == (301, plant.n_states) and torques.shape == (300,)
    assert seen == list(range(300))
    np.testing.assert_array_equal(plant.simulate(torques, DT), states)

    def hold(k, state):
        return 0.5 * (math.pi / 2 - state[0]) - 0.05 * state[plant.n_modes + 1]

    states, torques = plant.simulate_closed_loop(hold, 3000, DT)
    assert plant.hub_angle(states)[-1] == pytest.approx(math.pi / 2, abs=0.05)
    np.testing.assert_array_equal(plant.simulate(torques, DT), states)


def test_outputs_vectorised(plant):
    s = plant.simulate(0.05 * np.ones(50), DT)
    assert s.shape == (51, plant.n_states)
    np.testing.assert_array_equal(s[0], 0.0)
    stack = np.stack([s, 2 * s])
    assert plant.tip_deflection(stack).shape == (2, 51)
    np.testing.assert_allclose(plant.tip_deflection(s), s[:, 1:4] @ plant.phi_tip)
    np.testing.assert_allclose(plant.tip_rate(s), s[:, 5:8] @ plant.phi_tip)
    np.testing.assert_array_equal(plant.hub_angle(stack)[1], 2 * s[:, 0])
    np.testing.assert_array_equal(plant.hub_rate(s), s[:, 4])
    acc = plant.hub_acceleration(s[:-1], 0.05 * np.ones(50))
    # theta'' at rest under a torque step is T / I_high_frequency (the modes lag).
    assert acc[0] == pytest.approx(0.05 / plant.I_high_frequency, rel=1e-12)
    # hub rate increments agree with the sampled acceleration to the step's order.
    np.testing.assert_allclose(np.diff(plant.hub_rate(s)), acc * DT, rtol=0.05, atol=1e-3 * np.abs(acc * DT).max())


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "name",
    ["rho", "E", "h", "width", "L", "area", "area_moment", "I_hub", "I_beam_table", "r0"],
)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan])
def test_constructor_rejects_bad_reals(name, bad):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        HubBeam(**{name: bad})


@pytest.mark.parametrize("name", ["n_modes", "substeps"])
def test_constructor_rejects_bad_integers(name):
    with pytest.raises(ValueError, match=rf"^{name}:"):
        HubBeam(**{name: 0})
    with pytest.raises(TypeError, match=rf"^{name}:"):
        HubBeam(**{name: 2.5})
    with pytest.raises(TypeError, match=rf"^{name}:"):
        HubBeam(**{name: True})


def test_constructor_rejects_non_numbers():
    with pytest.raises(TypeError, match=r"^L:"):
        HubBeam(L="0.5")


def test_method_validation(plant):
    ns = plant.n_states
    with pytest.raises(ValueError, match=r"^dt:"):
        plant.step(np.zeros(ns), 0.0, -1e-3)
    with pytest.raises(ValueError, match=r"^dt:.*stability"):
        HubBeam(substeps=1).simulate(np.zeros(3), 0.02)
    with pytest.raises(ValueError, match=r"^state:"):
        plant.step(np.zeros(ns + 1), 0.0, DT)
    with pytest.raises(ValueError, match=r"^torque:"):
        plant.step(np.zeros(ns), math.nan, DT)
    with pytest.raises(ValueError, match=r"^torque:"):
        plant.simulate([0.0, math.inf], DT)
    with pytest.raises(ValueError, match=r"^x0:"):
        plant.simulate([0.0], DT, x0=np.zeros(3))
    with pytest.raises(ValueError, match=r"^states:"):
        plant.tip_deflection(np.zeros((5, 3)))
    with pytest.raises(ValueError, match=r"^torques:"):
        plant.hub_acceleration(np.zeros((5, ns)), np.zeros(4))
    with pytest.raises(TypeError, match=r"^controller:"):
        plant.simulate_closed_loop(None, 3, DT)
    with pytest.raises(ValueError, match=r"^torque:"):
        plant.simulate_closed_loop(lambda k, x: math.nan, 3, DT)
    with pytest.raises(ValueError, match=r"^n_steps:"):
        plant.simulate_closed_loop(lambda k, x: 0.0, -1, DT)
    with pytest.raises(ValueError, match=r"^x:"):
        plant.mode_shapes(plant.L * 1.01)
    with pytest.raises(ValueError, match=r"^derivative:"):
        plant.mode_shapes(0.1, derivative=5)


def test_immutable(plant):
    with pytest.raises(AttributeError):
        plant.L = 1.0
    with pytest.raises(ValueError):
        plant.b[0] = 1.0
    assert plant.n_states == 8


@pytest.mark.parametrize("kw, name", [(dict(L=1e300), "L"), (dict(rho=5e-324), "rho"), (dict(r0=2.0**70), "r0"),
                                      (dict(L=1e-100), "L"), (dict(I_hub=1e308, I_beam_table=1e308), "I_")])
def test_parameters_with_non_finite_modal_data_are_rejected(kw, name):
    with pytest.raises(ValueError, match="^" + name):
        HubBeam(**kw)


def test_discretize_with_non_finite_result_names_dt():
    with pytest.raises(ValueError, match="^dt:"):
        HubBeam().discretize(1e100)
