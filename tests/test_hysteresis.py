"""flexctl.hysteresis: Everett tables by quadrature, FORC experiments, the constrained fit and its error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import dblquad

from flexctl import _testing
from flexctl import hysteresis as hy
from flexctl.hysteresis import cell_masses, everett_from_masses
from flexctl.reference import Preisach


def test_uniform_density_table_is_exact():
    # mu = c on the triangle: E(a, b) = c (a - b)^2 / 2
    c = 0.7
    e = hy.everett_table(lambda a, b: c + 0.0 * a, -2.0, 3.0, 11, order=2)
    nodes = np.linspace(-2.0, 3.0, 11)
    i, j = np.tril_indices(11)
    np.testing.assert_allclose(e[i, j], c * (nodes[i] - nodes[j]) ** 2 / 2, rtol=1e-13, atol=1e-14)
    # a linear density is integrated exactly too: mu = alpha - beta gives E = (a - b)^3 / 6
    e = hy.everett_table(lambda a, b: a - b, 0.0, 1.0, 6, order=2)
    nodes = np.linspace(0.0, 1.0, 6)
    i, j = np.tril_indices(6)
    np.testing.assert_allclose(e[i, j], (nodes[i] - nodes[j]) ** 3 / 6, rtol=1e-13, atol=1e-15)


def test_gaussian_table_matches_adaptive_quadrature():
    mu = hy.GaussianDensity.interaction_coercivity(0.0, 30.0, 4.0, 4.0)
    e = hy.everett_table(mu, -50.0, 50.0, 33)
    for a, b, i, j in ((50.0, -50.0, 32, 0), (12.5, -9.375, 20, 13)):
        ref, _ = dblquad(lambda beta, alpha: float(mu(alpha, beta)), b, a, lambda al: b, lambda al: al,
                         epsabs=1e-13, epsrel=1e-11)
        assert e[i, j] == pytest.approx(ref, rel=1e-8)
    # a normalised Gaussian: the triangle holds most of its mass (not the tails past +-50 V nor k < 0)
    assert 0.6 < e[-1, 0] < 1.0
    assert np.all(cell_masses(e)[np.tril_indices(33, -1)] >= 0)


def test_gaussian_density_parametrisation():
    mu = hy.GaussianDensity.interaction_coercivity(1.0, 2.0, 3.0, 0.5, mass=4.0)
    # alpha = g + k, beta = g - k: the peak sits at (1 + 3, 1 - 3)
    assert (mu.mean_alpha, mu.mean_beta) == (4.0, -2.0)
    assert mu(4.0, -2.0) > mu(4.1, -2.0) and mu(4.0, -2.0) > mu(4.0, -1.9)
    det = mu.cov_aa * mu.cov_bb - mu.cov_ab**2
    assert float(mu(4.0, -2.0)) == pytest.approx(4.0 / (2 * math.pi * math.sqrt(det)), rel=1e-14)
    with pytest.raises(ValueError, match="^sigma_interaction: "):
        hy.GaussianDensity.interaction_coercivity(0.0, 0.0, 1.0, 1.0)


def test_pzt_table_spans_the_drive_range():
    e, lo, hi = hy.pzt_everett(48)
    assert (lo, hi) == (-50.0, 50.0) and e[-1, 0] == pytest.approx(50.0, rel=1e-15)
    p = Preisach(e, lo, hi)
    u = hy.decaying_triangle(50.0, 1, 400)
    y = p.run(u)
    width = hy.loop_width(u, y)
    assert 0.1 * 100 < width < 0.2 * 100  # a major loop 10-20 % of the span wide


def test_forc_experiment_identity():
    e, lo, hi = hy.pzt_everett(40)
    p = Preisach(e, lo, hi)
    alphas = np.array([-30.0, 0.0, 17.3, 50.0])
    f = hy.forc_experiment(p, alphas, lo, hi, n_beta=7)
    assert f.alpha.size == 4 * 7
    assert np.all(f.beta <= f.alpha) and np.all(f.beta >= lo)
    for a, b, ya, y in zip(f.alpha, f.beta, f.y_alpha, f.y):
        assert ya - y == pytest.approx(2.0 * p.everett(a, b), abs=1e-12 * p.span)
    # y(alpha) is the major ascending branch
    assert f.y_alpha[f.alpha == 50.0][0] == pytest.approx(p.span, abs=1e-12)


def test_design_rows_are_the_model_linearised_in_the_masses():
    gen = _testing.rng()
    g = 9
    m = np.tril(gen.uniform(0, 1, (g, g)), -1)
    p = Preisach(everett_from_masses(m), -1.0, 1.0)
    hists = hy.random_histories(gen, 3, -1.0, 1.0, reversals=6, samples=4)
    rows = hy.design_rows(hists, -1.0, 1.0, g)
    y = []
    for h in hists:
        p.reset()
        y.append(p.run(h))
    np.testing.assert_allclose(rows @ m[np.tril_indices(g, -1)], np.concatenate(y), atol=1e-12)


def test_fit_recovers_a_known_table_exactly():
    gen = _testing.rng(2)
    g = 10
    m = np.tril(gen.uniform(0.0, 1.0, (g, g)), -1)
    m[gen.random((g, g)) < 0.3] = 0.0  # some cells empty: the bound m >= 0 is active
    m[g - 1, 0] += 0.1
    truth_table = everett_from_masses(m)
    truth = Preisach(truth_table, 0.0, 1.0)
    forc = hy.forc_experiment(truth, np.linspace(0.0, 1.0, 2 * g)[1:], 0.0, 1.0, n_beta=2 * g)
    fitted = hy.fit_forc(forc, g)
    np.testing.assert_allclose(fitted, truth_table, atol=1e-9)


def test_fit_from_forc_generalises_to_held_out_histories():
    e, lo, hi = hy.pzt_everett(64)
    truth = Preisach(e, lo, hi)
    forc = hy.forc_experiment(truth, np.linspace(lo, hi, 25)[1:], lo, hi, n_beta=12)
    fine = hy.fit_forc(forc, 24)
    coarse = hy.fit_forc(forc, 4)
    held_out = hy.random_histories(_testing.rng(5), 10, lo, hi)
    err_fine = hy.identification_error(truth, Preisach(fine, lo, hi), held_out)
    err_coarse = hy.identification_error(truth, Preisach(coarse, lo, hi), held_out)
    assert err_fine < 1e-2
    assert err_coarse > 3 * err_fine  # the metric sees a poor model
    assert hy.identification_error(truth, Preisach(e, lo, hi), held_out) == 0.0
    # the fitted table is the truth's Everett function at the coarse nodes, up to the interpolation it absorbs
    nodes = np.linspace(lo, hi, 24)
    i, j = np.tril_indices(24)
    truth_at_nodes = np.array([truth.everett(nodes[a], nodes[b]) for a, b in zip(i, j)])
    assert np.max(np.abs(fine[i, j] - truth_at_nodes)) < 3e-2 * truth.span


def test_fit_keeps_the_constraints_with_noisy_data():
    e, lo, hi = hy.pzt_everett(48)
    truth = Preisach(e, lo, hi)
    forc = hy.forc_experiment(truth, np.linspace(lo, hi, 17)[1:], lo, hi, n_beta=10)
    gen = _testing.rng(8)
    noisy = hy.Forc(forc.alpha, forc.beta, forc.y_alpha + gen.normal(0, 0.5, forc.y.size),
                    forc.y + gen.normal(0, 0.5, forc.y.size), lo, hi)
    for ridge in (0.0, 1e-3):
        t = hy.fit_forc(noisy, 16, ridge=ridge)
        masses = cell_masses(t)[np.tril_indices(16, -1)]
        assert np.all(masses >= -64 * np.finfo(float).eps * t[-1, 0])
        # monotone Everett function: E(i, j) non-decreasing in i and non-increasing in j (E(i, i) = 0)
        low = np.tril(t, -1)
        assert np.all(np.diff(low, axis=0) >= -1e-12) and np.all(np.diff(low, axis=1) <= 1e-12)
        p = Preisach(t, lo, hi)  # a valid table
        assert p.span == pytest.approx(50.0, rel=0.05)


def test_fit_rejects_bad_data():
    with pytest.raises(ValueError, match="^outputs: "):
        hy.fit_everett([[0.1, 0.2]], [[0.0]], 0.0, 1.0, 4)
    with pytest.raises(ValueError, match="^outputs: "):
        hy.fit_everett([[0.1, 0.2]], [[0.0, math.nan]], 0.0, 1.0, 4)
    with pytest.raises(ValueError, match="^ridge: "):
        hy.fit_everett([[0.1, 0.2]], [[0.0, 0.1]], 0.0, 1.0, 4, ridge=-1.0)
    with pytest.raises(ValueError, match="^density: "):
        hy.everett_table(lambda a, b: a - 10.0, 0.0, 1.0, 4)
    with pytest.raises(ValueError, match="^u_max: "):
        hy.everett_table(lambda a, b: a, 1.0, 1.0, 4)


def test_inputs_and_loop_width():
    gen = _testing.rng(9)
    for h in hy.random_histories(gen, 5, -2.0, 3.0):
        assert np.all((h >= -2.0) & (h <= 3.0)) and h.size == 12 * 8
    u = hy.decaying_triangle(10.0, 3, 40, decay=0.5)
    assert u[0] == -10.0 and u.max() == 10.0 and u[-1] == -2.5 and u.size == 3 * 40 + 1
    # a parallelogram loop: up branch x + 1, down branch x - 1 -> width 2
    x = np.concatenate([np.linspace(-1, 1, 50), np.linspace(1, -1, 50)[1:]])
    y = np.concatenate([np.linspace(-1, 1, 50) + 1.0, np.linspace(1, -1, 50)[1:] - 1.0])
    assert hy.loop_width(x, y) == pytest.approx(2.0, abs=1e-12)
    assert hy.loop_width(x, x) == 0.0
