"""Shaped steps on the two-mass plant (Jalili & Olgac 1998, eq. 27) and the analytic residual-vibration curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from flexctl import _core, shaping, sim
from flexctl.papers.demos import shaping as demo
from flexctl.papers.plants import TwoMass

import _bounds as bounds


def residual(shaper, ratio, rounding="split"):
    t, states, _ = demo.simulate(shaper, ratio) if rounding == "split" else _nearest(shaper, ratio)
    after = t >= shaper.duration + 2 * demo.DT
    return sim.peak_to_peak(TwoMass.deflection(states[after]))


def _nearest(shaper, ratio):
    n = int(round((shaping.zvdd(TwoMass().wn).duration + demo.SETTLE) / demo.DT))
    u = _core.ImpulseShaper(shaper, demo.DT, rounding="nearest").run(np.ones(n))
    return sim.time_vector(n + 1, demo.DT), sim.run_linear(TwoMass(k=ratio), u, demo.DT), u


def test_two_mass_zoh_is_exact():
    p = TwoMass(m1=1.3, m2=0.7, k=2.1)
    ad, bd = p.discretize(0.01)
    # against the exact exp([[A, B], [0, 0]] T) of the doubles (Taylor series in rational arithmetic, remainder
    # bounded), within the derived error bound of the ZOH through scipy's expm (tests/_bounds.py:
    # zoh_exact_and_bound: the rounding of X = T [[A, B], [0, 0]], the Pade truncation, evaluation and solve)
    ad_exact, bd_exact, beta = bounds.zoh_exact_and_bound(p.a, p.b, 0.01)
    assert np.all(bounds.abs_diff(ad, ad_exact) <= beta)
    assert np.all(bounds.abs_diff(bd, bd_exact) <= beta)
    assert p.wn == pytest.approx(math.sqrt(2.1 * 2.0 / (1.3 * 0.7)))
    x = sim.run_linear(p, np.ones(100), 0.01)
    # momentum theorem: total momentum = force * time
    assert p.m1 * x[-1, 2] + p.m2 * x[-1, 3] == pytest.approx(1.0, rel=1e-12)


def test_zv_leaves_almost_nothing_at_nominal_stiffness():
    wn = TwoMass().wn
    unshaped = residual(shaping.custom([1.0], [0.0]), 1.0)
    assert unshaped == pytest.approx(1.0, rel=1e-3)  # p2p deflection of a unit step: 2 F m2/((m1+m2) k)
    assert residual(shaping.zv(wn), 1.0) < 1e-6 * unshaped
    # rounding the 2221.44-sample delay to 2221 samples moves the second impulse by delta = -0.44 ms:
    # |0.5 + 0.5 exp(j wn (T + delta))| = |sin(wn delta / 2)| of the unshaped vibration (3.1e-4)
    delta = round(math.pi / wn / demo.DT) * demo.DT - math.pi / wn
    assert residual(shaping.zv(wn), 1.0, rounding="nearest") / unshaped == pytest.approx(
        abs(math.sin(wn * delta / 2)), rel=1e-2)


@pytest.mark.parametrize("ratio", [0.8, 1.2])
def test_zvd_zvdd_more_robust_than_zv(ratio):
    wn = TwoMass().wn
    r = {n: residual(f(wn), ratio) for n, f in (("zv", shaping.zv), ("zvd", shaping.zvd), ("zvdd", shaping.zvdd))}
    assert r["zvdd"] < r["zvd"] < r["zv"]
    # and each close to the analytic prediction for the mode at sqrt(ratio) wn
    unshaped = residual(shaping.custom([1.0], [0.0]), ratio)
    for n, f in (("zv", shaping.zv), ("zvd", shaping.zvd), ("zvdd", shaping.zvdd)):
        predicted = shaping.residual_vibration(f(wn), math.sqrt(ratio) * wn, 0.0)
        assert r[n] / unshaped == pytest.approx(predicted, rel=2e-3, abs=1e-6)


def _envelope(x, xdot, target, w, zeta):
    """Amplitude of the free damped oscillation about `target` from (x, x')."""
    wd = w * math.sqrt(1 - zeta**2)
    y = x - target
    return math.hypot(y, (xdot + zeta * w * y) / wd)


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.2])
@pytest.mark.parametrize("design", [shaping.zv, shaping.zvd, shaping.mzv, shaping.ei])
@pytest.mark.parametrize("error", [0.7, 1.0, 1.3])
def test_analytic_residual_matches_simulated_damped_plant(design, zeta, error):
    """x'' + 2 zeta w x' + w^2 x = w^2 u, shaped step integrated exactly between impulses."""
    wn = 3.0
    s = design(wn, zeta)
    w = wn * error
    a = np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])
    b = np.array([0.0, w * w])
    x = np.zeros(2)
    level = 0.0
    times = list(s.times) + [s.duration]
    for i in range(len(s)):
        level += s.amplitudes[i]
        dt = times[i + 1] - times[i]
        if dt > 0:
            phi = expm(a * dt)
            x = phi @ x + np.linalg.solve(a, (phi - np.eye(2)) @ b) * level
    shaped = _envelope(x[0], x[1], 1.0, w, zeta)
    unshaped = _envelope(0.0, 0.0, 1.0, w, zeta)  # an unshaped step applied when the shaper ends
    assert shaped / unshaped == pytest.approx(float(shaping.residual_vibration(s, w, zeta)), rel=1e-9, abs=1e-12)


def test_discrete_shaper_residual_matches_analytic_on_damped_plant():
    """Same check through the C++ shaper at a fine step (split delays), ZOH-exact plant."""
    wn, zeta, dt = 3.0, 0.05, 1e-4
    s = shaping.zvd(wn, zeta)

    class SecondOrder:
        def discretize(self, h):
            from flexctl.papers.plants._lti import zoh
            w = wn * 1.2
            return zoh(np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]]), np.array([[0.0], [w * w]]), h)

    n = int(s.duration / dt) + 10
    u = _core.ImpulseShaper(s, dt).run(np.ones(n))
    x = sim.run_linear(SecondOrder(), u, dt)[-1]
    measured = _envelope(x[0], x[1], 1.0, wn * 1.2, zeta) * math.exp(zeta * wn * 1.2 * 10 * dt)
    predicted = float(shaping.residual_vibration(s, wn * 1.2, zeta)) * _envelope(0, 0, 1.0, wn * 1.2, zeta)
    assert measured == pytest.approx(predicted, rel=2e-3)


@pytest.mark.parametrize("kw, name", [(dict(m1=5e-324), "m1"), (dict(m2=1e-320), "m2"), (dict(k=1e308), "k"),
                                      (dict(k=5e-324, m1=1e10), "k")])
def test_parameters_with_non_finite_matrices_are_rejected(kw, name):
    with pytest.raises(ValueError, match="^" + name + ":"):
        TwoMass(**kw)


@pytest.mark.parametrize("dt", [1e100, 1e300])
def test_discretize_with_non_finite_result_names_dt(dt):
    with pytest.raises(ValueError, match="^dt:"):
        TwoMass().discretize(dt)
    ad, bd = TwoMass().discretize(1e-3)
    assert np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))
