"""python-control / scipy interop: shaping.for_system, plant.linear(), sim with a python-control plant."""

from __future__ import annotations

import math
import sys

import control
import numpy as np
import pytest
import scipy.signal as signal

from flexctl import _core, interop, shaping, sim
from flexctl.papers import plants
from flexctl import _testing as testing
from flexctl.papers.demos import two_mass as tm

import _bounds as bounds


def mode_tf(wn, zeta, gain=1.0):
    return control.tf([gain * wn * wn], [1.0, 2.0 * zeta * wn, wn * wn])


def assert_shaper(got, want, rtol=1e-9):
    assert got.name == want.name
    np.testing.assert_allclose(got.amplitudes, want.amplitudes, rtol=rtol, atol=1e-15)
    np.testing.assert_allclose(got.times, want.times, rtol=rtol, atol=1e-15)


def jacobian(f, x, h=1e-6):
    """Central differences of f at x (step relative to |x_i|, at least h)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.size):
        step = h * max(1.0, abs(x[i]))
        e = np.zeros_like(x)
        e[i] = step
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2.0 * step))
    return np.stack(cols, axis=-1)


# -- for_system ------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", interop.KINDS)
def test_one_mode_gives_that_modes_design(kind):
    wn, zeta = 7.3, 0.04
    assert_shaper(shaping.for_system(mode_tf(wn, zeta), kind), getattr(shaping, kind)(wn, zeta))


def test_several_modes_are_convolved_lowest_first_and_cancel_each_mode():
    modes = [(40.0, 0.1), (3.0, 0.02), (11.0, 0.0)]
    sys_ss = control.ss(mode_tf(*modes[0]) * mode_tf(*modes[1]) * mode_tf(*modes[2], gain=2.0))
    got = shaping.for_system(sys_ss, "zvd")
    want = shaping.convolve(*(shaping.zvd(w, z) for w, z in sorted(modes)))
    assert got.name == "zvd*zvd*zvd"
    assert_shaper(got, want)
    for w, z in modes:  # zero vibration (and zero derivative) left on every mode
        assert shaping.residual_vibration(got, w, z) < 1e-9
    # a well-damped pair and real poles are not "lightly damped"
    extra = sys_ss * control.tf([1.0], [1.0, 2.0 * 0.6 * 5.0, 25.0]) * control.tf([1.0], [1.0, 2.0])
    assert [m[0] for m in interop.modes(extra)] == pytest.approx([3.0, 11.0, 40.0], rel=1e-9)
    assert [m[0] for m in interop.modes(extra, zeta_max=0.7)] == pytest.approx([3.0, 5.0, 11.0, 40.0], rel=1e-9)


def test_design_options_reach_the_design():
    got = shaping.for_system(mode_tf(2.0, 0.0), "ei", vtol=0.1)
    assert_shaper(got, shaping.ei(2.0, 0.0, vtol=0.1))
    assert not np.allclose(got.amplitudes, shaping.ei(2.0, 0.0).amplitudes)


@pytest.mark.parametrize("form", ["tf", "zpk", "ss", "dlti", "control_discrete"])
def test_scipy_and_discrete_systems_give_the_same_modes(form):
    wn, zeta, dt = 5.0, 0.03, 1e-3
    num, den = [wn * wn], [1.0, 2.0 * zeta * wn, wn * wn]
    a, b, c = [[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]], [[0.0], [1.0]], [[wn * wn, 0.0]]
    systems = {
        "tf": lambda: signal.lti(num, den),
        "zpk": lambda: signal.lti(*signal.tf2zpk(num, den)),
        "ss": lambda: signal.lti(a, b, c, [[0.0]]),
        "dlti": lambda: signal.lti(a, b, c, [[0.0]]).to_discrete(dt),
        "control_discrete": lambda: control.c2d(control.tf(num, den), dt),
    }
    [(w, z)] = interop.modes(systems[form]())
    assert w == pytest.approx(wn, rel=1e-9) and z == pytest.approx(zeta, rel=1e-7)
    assert_shaper(shaping.for_system(systems[form]()), shaping.zvd(wn, zeta), rtol=1e-7)


def test_discrete_pole_on_the_negative_real_axis_is_not_a_mode():
    sysd = control.tf([1.0], [1.0, 0.5], 0.01) * control.c2d(mode_tf(3.0, 0.05), 0.01)
    assert len(interop.modes(sysd)) == 1


def test_rejections_name_the_argument():
    with pytest.raises(ValueError, match="^sys: no lightly damped pole pair"):
        shaping.for_system(control.tf([1.0], [1.0, 3.0, 2.0]))
    with pytest.raises(ValueError, match="^kind: expected one of"):
        shaping.for_system(mode_tf(1.0, 0.0), "zzz")
    with pytest.raises(TypeError, match="^sys: expected a control"):
        shaping.for_system([1.0, 2.0])
    with pytest.raises(ValueError, match="^zeta_max: must be in"):
        interop.modes(mode_tf(1.0, 0.0), zeta_max=1.0)
    with pytest.raises(ValueError, match="^sys: a discrete system with an unspecified sample time"):
        interop.modes(control.tf([1.0], [1.0, -1.9, 0.95], True))
    with pytest.raises(ValueError, match="^wn"):  # the design's own check: a mode at 0 rad/s cannot occur
        shaping.zvd(0.0)


def test_without_python_control_the_error_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # import control -> ImportError
    for plant in (plants.TwoMass(), plants.PZT()):
        with pytest.raises(ImportError, match=r"linear\(\) needs python-control: install the extra flexctl\[control\]"):
            plant.linear()
    # scipy systems need no python-control
    assert len(shaping.for_system(signal.lti([4.0], [1.0, 0.0, 4.0]))) == 3


# -- plant.linear() --------------------------------------------------------------------------------------------------

def test_two_mass_linear_is_the_closed_form_and_feeds_python_control():
    p = plants.TwoMass(1.0, 2.0, 3.0)
    g = p.linear()
    assert isinstance(g, control.StateSpace) and g.input_labels == ["u"] and g.output_labels == ["x2"]
    poles = sorted(g.poles(), key=lambda z: z.imag)
    np.testing.assert_allclose(poles, [-1j * p.wn, 0, 0, 1j * p.wn], atol=1e-7)
    w = np.array([0.3, 1.0, 4.0])  # Bode data from python-control vs k / (m1 m2 (jw)^2 ((jw)^2 + wn^2))
    resp = g.frequency_response(w)
    want = p.k / (p.m1 * p.m2 * (1j * w) ** 2 * ((1j * w) ** 2 + p.wn ** 2))
    np.testing.assert_allclose(resp.magnitude.ravel(), np.abs(want), rtol=1e-10)
    assert_shaper(shaping.for_system(p), shaping.zvd(p.wn, 0.0))
    # pole placement by python-control on the plant's matrices
    want_poles = [-1.0, -2.0, -1.5 + 1.0j, -1.5 - 1.0j]
    gain = control.place(g.A, g.B, want_poles)
    # Derived, not measured (tests/_bounds.py: eigvals_at_poles): the exact A - B K has its eigenvalues at the
    # poles up to the backward error of the placement (scipy's place_poles, Kautsky, Nichols & Van Dooren 1985:
    # QR factorisations and one LU solve, each backward stable, a residual <= n^3 u (||A||_F + ||B||_F ||K||_F +
    # ||Lambda||_F) ||X||_F, Higham 2002, Thm. 19.4 and 9.4); the double A - B K rounds each entry twice (the
    # single-input product and the difference: gamma(2) (|A| + |B| |K|)).
    a, b, k = np.asarray(g.A), np.asarray(g.B), np.asarray(gain)
    n = a.shape[0]
    forming = np.linalg.norm(bounds.gamma(2) * (np.abs(a) + np.abs(b) @ np.abs(k)))
    placement = n ** 3 * bounds.U * (np.linalg.norm(a) + np.linalg.norm(b) * np.linalg.norm(k)
                                     + np.linalg.norm(want_poles))
    w, tol, _, _ = bounds.eigvals_at_poles(a - b @ k, forming + placement, want_poles, np.zeros(n))
    assert np.all(np.abs(w - np.asarray(want_poles)) <= tol)


def test_pzt_linear_matches_eq_1():
    p = plants.PZT()
    g = p.linear()
    assert float(control.dcgain(g)) == pytest.approx(p.dc_gain, rel=1e-12)
    np.testing.assert_allclose(np.sort_complex(g.poles()), np.sort_complex(p.poles()), rtol=1e-10)
    np.testing.assert_allclose(np.sort_complex(g.zeros()), np.sort_complex(p.zeros()), rtol=1e-8)
    num, den = p.transfer_function()
    w = np.array([100.0, 1520.0, 5000.0])
    np.testing.assert_allclose(g.frequency_response(w).magnitude.ravel(),
                               np.abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)), rtol=1e-9)
    # zeta_2 = 0.39 is not lightly damped by default
    assert [m[0] for m in interop.modes(g)] == pytest.approx([p.w_1], rel=1e-12)
    assert [m[0] for m in interop.modes(g, zeta_max=0.5)] == pytest.approx([p.w_1, p.w_2], rel=1e-12)


def test_hub_beam_linear_modes_are_the_free_hub_modes():
    p = plants.HubBeam()
    g = p.linear()
    wn, zeta = p.linear_modes()
    got = interop.modes(g)
    np.testing.assert_allclose([m[0] for m in got], wn, rtol=1e-9)
    assert [m[1] for m in got] == list(zeta)
    x = testing.rng().normal(size=p.n_states)
    np.testing.assert_allclose(g.C @ x, [p.hub_angle(x), p.tip_deflection(x)], rtol=1e-14)


def test_pmdc_arm_linear_is_the_jacobian_at_rest():
    p = plants.PmdcArm()
    q = np.array([0.3, 0.6, -0.9])
    g = p.linear(q)
    x0 = np.concatenate([q, np.zeros(3), p.holding_current(q)])
    v0 = p.R_a * x0[6:]
    np.testing.assert_allclose(p.derivatives(x0, v0), 0.0, atol=1e-12)  # an equilibrium
    np.testing.assert_allclose(g.A, jacobian(lambda x: p.derivatives(x, v0), x0), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(g.B, jacobian(lambda v: p.derivatives(x0, v), v0), rtol=1e-6, atol=1e-6)
    with pytest.raises(ValueError, match="^q: expected"):
        p.linear([0.0, 0.0])


def test_r_theta_z_linear_is_the_jacobian_at_a_moving_point():
    p = plants.RThetaZRobot()
    x = np.array([0.2, 0.4, 0.1, 0.7, -0.05, 0.003])
    u = np.array([1.0, -2.0, 30.0])
    g = p.linear(x, u)
    np.testing.assert_allclose(g.A, jacobian(lambda xx: p.derivative(xx, u), x), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(g.B, jacobian(lambda uu: p.derivative(x, uu), u), rtol=1e-6, atol=1e-9)
    rest = p.linear()  # default: rest at the origin, u holding Z against gravity
    np.testing.assert_allclose(rest.A[5, 5], -(p.b_Z + p.F_Z / p.coulomb_velocity) / p.M4, rtol=1e-14)


# -- flexctl.sim with a python-control plant --------------------------------------------------------------------------

def test_run_linear_takes_python_control_and_scipy_systems():
    p, dt = plants.TwoMass(1.0, 1.0, 2.0), 1e-2
    u = testing.random_signal(testing.rng(), 400)
    want = sim.run_linear(p, u, dt)
    cont = p.linear()
    disc = control.c2d(cont, dt, "zoh")
    for plant in (disc, cont, signal.StateSpace(cont.A, cont.B, cont.C, cont.D),
                  signal.StateSpace(disc.A, disc.B, disc.C, disc.D, dt=dt)):
        np.testing.assert_allclose(sim.run_linear(plant, u, dt), want, rtol=0, atol=1e-12 * np.max(np.abs(want)))
    # the output through the realisation equals python-control's own simulation of the discrete system
    y = control.forced_response(disc, U=u).outputs
    np.testing.assert_allclose(sim.run_linear(disc, u, dt)[:-1] @ disc.C.ravel(), y, rtol=0,
                               atol=1e-12 * np.max(np.abs(y)))
    with pytest.raises(ValueError, match="^dt: the system's sample time is 0.01, not 0.02"):
        sim.run_linear(disc, u, 0.02)
    with pytest.raises(TypeError, match="^plant: expected an object with discretize"):
        sim.run_linear(object(), u, dt)


def test_run_closed_loop_takes_a_discrete_system():
    k, n = 0.7, 3000
    p = plants.TwoMass(tm.M1, tm.M2, k)
    ad, bd = p.discretize(tm.DT)
    c = p.measure(np.eye(4), tm.K_NOMINAL).T
    xd = tm.reference("TO-SMCPE", None, n, tm.DT)
    b = p.nominal_input_gain(tm.K_NOMINAL)

    def controller():
        return _core.Smcpe(tm.DT, list(tm.SURFACE), tm.P_GAIN, tm.K_SWITCH, tm.EPS, b, -tm.U_MAX, tm.U_MAX)

    want = sim.run_closed_loop(controller(), ad, bd, c, xd)
    got = sim.run_closed_loop(controller(), control.ss(ad, bd, c, np.zeros((4, 1)), tm.DT), None, None, xd)
    for g_, w_ in zip(got, want):
        assert g_.tobytes() == w_.tobytes()
    assert math.isfinite(float(np.max(np.abs(want[0]))))
    with pytest.raises(ValueError, match="^A: a continuous system"):
        sim.run_closed_loop(controller(), p.linear(), None, None, xd)
    with pytest.raises(TypeError, match="^B: with a system as A"):
        sim.run_closed_loop(controller(), control.ss(ad, bd, c, 0, tm.DT), bd, None, xd)
