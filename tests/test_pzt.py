"""flexctl.papers.plants.PZT: the Table I dynamics (Xu & Meckl, eq. 1) behind a Preisach hysteresis, exact ZOH at 0.2 ms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from scipy.linalg import eigvals

from flexctl import hysteresis as hy
from flexctl.papers.plants import PZT
from flexctl.papers.plants.pzt import DT
from flexctl.reference import Preisach

import _bounds as bounds

TWO_PI = 2.0 * math.pi


def transfer(p: PZT, s):
    """C (s I - A)^-1 B of the realisation."""
    return np.array([(p.c @ np.linalg.solve(x * np.eye(4) - p.a, p.b))[0, 0] for x in np.atleast_1d(s)])


def test_dc_gain_is_table_one_closed_form():
    """Each step against an exact value, within a derived rounding bound (Higham 2002, sec. 2.2 and 3.1)."""
    p = PZT()
    expected = 97000.0 * (1643.0 / 242.0) ** 2 / (TWO_PI * 777.0) ** 2  # K w_z^2 / (w_1^2 w_2^2), um/V
    # Both are Q = K f_z^2 / (f_1^2 f_2^2 tau^2), tau = 2.0 * math.pi (the same double in both), rounded: a
    # product or quotient rounds once (u), x ** 2 (pow, within 1 ulp) counts twice, and a rounded factor that is
    # squared counts twice. dc_gain: w_z, w_1 (2 each, squared), the ratio (2), its square (2), K * (1), w_2 (2),
    # its square (2), the quotient (1): 14 roundings; expected: 1643 / 242 (2), its square (2), 97000 * (1),
    # tau * 777 (2), its square (2), the quotient (1): 10. So |dc_gain - expected| <= (gamma(14) + gamma(10)) Q
    # with Q <= expected (1 + gamma(10)) (Higham 2002, Lemma 3.1).
    rel = (bounds.gamma(14) + bounds.gamma(10)) * (1.0 + bounds.gamma(10))
    assert abs(p.dc_gain - expected) <= rel * expected
    assert p.dc_gain == pytest.approx(0.18759, rel=1e-4)  # Table I to the 5 digits quoted
    # The realisation's exact DC gain: -A^-1 b = (1, 0, 1, 0) (the first rows of each section give eta_i = 0,
    # xi_1 = u, xi_2 = xi_1, exactly for the doubles), so -c A^-1 b = c_0 + c_2 = fl(g fl(r r)) +
    # fl(g fl(1 - fl(r r))) = g (1 + d), |d| <= gamma(2) (0 < r r < 1).
    a, b, c = p.a, p.b, p.c
    x_exact = -bounds.solve(bounds.exact(a), bounds.exact(b))
    g_exact = (bounds.exact(c) @ x_exact)[0, 0]
    assert abs(float(g_exact - bounds.Fraction(p.dc_gain))) <= bounds.gamma(2) * p.dc_gain
    # numpy's solve against it: Higham 2002, Thm. 9.4 and 7.2 (tests/_bounds.py: solve_error_bound), and the
    # 4-term dot product with c (gamma(4) |c| |x_hat|)
    x_hat = np.linalg.solve(a, b)
    got = (-c @ x_hat)[0, 0]
    tol = np.linalg.norm(c) * bounds.solve_error_bound(a, x_hat) + bounds.gamma(4) * (np.abs(c) @ np.abs(x_hat))[0, 0]
    assert abs(float(bounds.Fraction(got) - g_exact)) <= bounds.inflate(tol, 4)
    # The discrete DC gain c (I - Ad)^-1 Bd of the exact ZOH is -c A^-1 b exactly ((I - e^(A T))^-1 int_0^T e^(A s)
    # ds b = -A^-1 b); the computed (Ad, Bd) are within beta of the exact ones (tests/_bounds.py:
    # zoh_exact_and_bound, in the 2-norm), and I - Ad rounds once more (u |I - Ad|, of 2-norm <= u ||I - Ad||_F).
    ad, bd = p.discretize(DT)
    _, _, beta = bounds.zoh_exact_and_bound(a, b, DT)
    i_ad = np.eye(4) - ad
    y_hat = np.linalg.solve(i_ad, bd)
    got = (c @ y_hat)[0, 0]
    sb = bounds.solve_error_bound(i_ad, y_hat, a_error=beta + bounds.U * np.linalg.norm(i_ad), b_error=beta)
    tol = np.linalg.norm(c) * sb + bounds.gamma(4) * (np.abs(c) @ np.abs(y_hat))[0, 0]
    assert abs(float(bounds.Fraction(got) - g_exact)) <= bounds.inflate(tol, 4)


def test_poles_and_damping_match_table_one():
    """eig(A) at the closed-form poles within a derived bound (tests/_bounds.py: eigvals_at_poles). The model
    matrix has exactly the poles w_i (-zeta_i +- j sqrt(1 - zeta_i^2)) of the doubles w_i, zeta_i (the sections'
    characteristic polynomials s^2 + 2 zeta w s + w^2); the double A differs from it only in -2 zeta_i w_i
    (one rounding: 2 zeta is exact), and poles() rounds each part at most 3 times (zeta w; zeta^2, 1 - zeta^2,
    sqrt, w *, amplified by zeta^2 / (1 - zeta^2) < 1 in 1 - zeta^2): |pole error| <= gamma(5) |pole|."""
    p = PZT()
    a = p.a
    poles = p.poles()
    model_error = bounds.U * math.hypot(a[1, 1], a[3, 3])
    w, tol, _, _ = bounds.eigvals_at_poles(a, model_error, poles, bounds.gamma(5) * np.abs(poles))
    assert np.all(np.abs(w - poles) <= tol)
    # LAPACK's real Schur form standardises a 2 x 2 block to an exact conjugate pair (xLANV2 returns
    # (rt1r, rt1i), (rt1r, -rt1i)): the pairs are conjugate exactly
    assert np.all(w[1::2] == np.conj(w[0::2]))
    for i, (zeta, f) in enumerate(((0.008, 242.0), (0.39, 777.0))):
        wn = TWO_PI * f
        near, t = w[2 * i : 2 * i + 2], tol[2 * i : 2 * i + 2]
        # |pole| = w (1 + gamma(5)) (the parts' relative errors), np.abs (hypot) within 1 ulp
        assert np.all(np.abs(np.abs(near) - wn) <= t + bounds.gamma(8) * wn)
        # Re z / |z| moves by at most 2 |dz| / |z| under a perturbation dz; the pole's ratio is zeta (1 + gamma(6)),
        # the computed one rounds twice more (abs, the quotient)
        assert np.all(np.abs(-near.real / np.abs(near) - zeta) <= 2.0 * t / np.abs(near) * (1.0 + bounds.gamma(8))
                      + bounds.gamma(10) * zeta)
    # scipy's eigvals is the same LAPACK driver (xGEEV without vectors): the same bound holds for its values
    ws = eigvals(a)
    assert np.all(np.abs(ws[bounds.match(ws, poles)] - poles) <= tol)


def test_zeros_are_the_non_minimum_phase_pair():
    p = PZT()
    # invariant zeros: finite generalised eigenvalues of the Rosenbrock pencil [[A, B], [C, 0]] - s [[I, 0], [0, 0]]
    m = np.block([[p.a, p.b], [p.c, np.zeros((1, 1))]])
    n = np.zeros((5, 5))
    n[:4, :4] = np.eye(4)
    z = eigvals(m, n)
    z = z[np.isfinite(z)]
    assert z.size == 2
    wz = TWO_PI * 1643.0
    np.testing.assert_allclose(np.abs(z), wz, rtol=1e-9)
    np.testing.assert_allclose(z.real / np.abs(z), 0.70, rtol=1e-9)  # right half-plane: + zeta_z
    np.testing.assert_allclose(np.sort_complex(z), np.sort_complex(p.zeros()), rtol=1e-9)


def test_realisation_is_the_transfer_function_of_eq_1():
    p = PZT()
    num, den = p.transfer_function()
    s = 1j * TWO_PI * np.array([1.0, 100.0, 242.0, 500.0, 777.0, 1643.0, 5000.0])
    np.testing.assert_allclose(transfer(p, s), np.polyval(num, s) / np.polyval(den, s), rtol=1e-10)


def test_the_zero_pair_choice_costs_360_degrees_of_phase():
    # consequence of reading Table I's zero pair as non-minimum-phase: at high frequency the two pole pairs give
    # -360 deg and the right-half-plane zero pair another -180 (wz^2 - w^2 - 2j zeta_z wz w), where a left-half-plane
    # pair would give +180, with the same magnitude curve (an all-pass factor apart)
    p = PZT()
    w = TWO_PI * np.logspace(0, 6, 2000)
    phase = np.degrees(np.unwrap(np.angle(transfer(p, 1j * w))))
    assert phase[0] == pytest.approx(0.0, abs=1.0)
    assert phase[-1] == pytest.approx(-540.0, abs=2.0)
    num, den = p.transfer_function()
    num_mp = num * np.array([1.0, -1.0, 1.0])  # the mirror-image (minimum-phase) zero pair
    g_mp = np.polyval(num_mp, 1j * w) / np.polyval(den, 1j * w)
    assert np.degrees(np.unwrap(np.angle(g_mp)))[-1] == pytest.approx(-180.0, abs=2.0)
    np.testing.assert_allclose(np.abs(g_mp), np.abs(transfer(p, 1j * w)), rtol=1e-8)


def test_zoh_is_exact():
    """(Ad, Bd) against the exact exp([[A, B], [0, 0]] T) of the double (A, B, T) (its Taylor series in rational
    arithmetic, remainder bounded), within the derived bound beta of scipy's expm (tests/_bounds.py:
    zoh_exact_and_bound); eig(Ad) at exp(p_i T) within eigvals_at_poles' bound."""
    p = PZT()
    ad, bd = p.discretize(DT)
    ad_exact, bd_exact, beta = bounds.zoh_exact_and_bound(p.a, p.b, DT)
    assert np.all(bounds.abs_diff(ad, ad_exact) <= beta)
    assert np.all(bounds.abs_diff(bd, bd_exact) <= beta)
    # The model exp(A T) (A the double matrix) is within beta of Ad in the 2-norm (so sqrt(n) beta in the
    # Frobenius norm); its eigenvalues are exp(lambda_i T) with lambda_i the eigenvalues of the double A, within
    # r_A of the double poles (eigen_enclosure: |exp(lambda T) - exp(p T)| <= |exp(p T)| expm1(r_A T)); the
    # targets z = fl(exp(fl(p T))) round p T once per part (a relative change <= u |p T| of z) and the complex exp
    # (exp, cos, sin within 1 ulp each, two products): gamma(6) |z|.
    poles = p.poles()
    r_a, _ = bounds.eigen_enclosure(bounds.exact(p.a), poles)
    z = np.exp(poles * DT)
    pole_error = np.abs(z) * (math.expm1(r_a * DT) + 2.0 * bounds.U * np.abs(poles * DT) + bounds.gamma(6))
    w, tol, _, _ = bounds.eigvals_at_poles(ad, math.sqrt(ad.shape[0]) * beta, z, pole_error)
    assert np.all(np.abs(w - z) <= tol)
    # a held unit step is reproduced exactly at the samples: the analytic step response from partial fractions
    num, den = p.transfer_function()
    r, poles, _ = signal.residue(num, np.polymul(den, [1.0, 0.0]))
    n = 500
    t = np.arange(n + 1) * DT
    analytic = np.real(np.sum(r[None, :] * np.exp(np.outer(t, poles)), axis=1))
    x = np.zeros(4)
    y = [0.0]
    for _ in range(n):
        x = ad @ x + bd[:, 0]
        y.append(float(p.c[0] @ x))
    np.testing.assert_allclose(y, analytic, atol=1e-9 * p.dc_gain)


def test_simulate_runs_the_hysteresis_then_the_dynamics():
    e, lo, hi = hy.pzt_everett(32)
    p = PZT(hysteresis=Preisach(e, lo, hi))
    u = np.full(8000, 20.0)  # 1.6 s: the 242 Hz mode (zeta 0.008) decays by exp(-19)
    uc, y = p.simulate(u)
    fresh = Preisach(e, lo, hi)
    assert uc[0] == fresh.apply(20.0) and np.all(uc == uc[0])
    assert y.size == u.size + 1 and y[0] == 0.0
    assert y[-1] == pytest.approx(p.dc_gain * uc[0], rel=1e-6)
    # the hysteresis has memory across calls unless reset: down to 0 then back to 20 returns (return-point memory)
    uc2, _ = p.simulate(np.array([0.0, 20.0]), reset=False)
    assert uc2[1] == pytest.approx(uc[0], abs=1e-12)
    # the descending curve from 20 V lies above the ascending major branch (the rectangle's mass, >= 0)
    assert uc2[0] > Preisach(e, lo, hi).apply(0.0)
    # the default hysteresis is the PZT table over [-50, 50] V
    d = PZT()
    uc3, y3 = d.simulate(np.full(10, 50.0))
    assert uc3[-1] == pytest.approx(50.0, rel=1e-12)


def test_bad_parameters_are_named():
    for kw, name in (({"K": 0.0}, "K"), ({"K": math.nan}, "K"), ({"zeta_1": 1.0}, "zeta_1"),
                     ({"zeta_z": -0.1}, "zeta_z"), ({"f_z": math.inf}, "f_z"), ({"f_2": -1.0}, "f_2"),
                     ({"f_1": 1e300}, "f_1")):
        with pytest.raises(ValueError, match=f"^{name}: "):
            PZT(**kw)
    with pytest.raises(ValueError, match="^dt: "):
        PZT().discretize(-1.0)
    with pytest.raises(ValueError, match="^u: "):
        PZT().simulate(np.zeros((2, 2)))
