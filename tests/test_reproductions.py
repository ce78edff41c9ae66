"""Jalili & Olgac (1998)'s reproduction claims, asserted on the demos' published numbers.

Each demo runs once per session through the command line with ``--json --plot`` (tests/_demo_cache.py, shared
with test_demos.py), so the JSON path is what is tested; the tolerances are tight enough that a wrong plant,
controller or metric fails them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import _demo_cache
from flexctl import shaping
from flexctl.papers.demos import hub_beam as hb_demo
from flexctl.papers.demos import two_mass as tm_demo
from flexctl.papers.plants import TwoMass

pytestmark = pytest.mark.slow  # the demos run once each through the command line (tests/_demo_cache.py)

K_FIG9 = (0.4, 0.7, 1.0, 3.5)


@pytest.fixture(scope="module")
def two_mass():
    return _demo_cache.metrics("two-mass")


@pytest.fixture(scope="module")
def hub_beam():
    return _demo_cache.metrics("hub-beam")


def _tm_cases(metrics):
    return {(c["method"], c["profile"], c["k"]): c for c in metrics["cases"] + metrics["variants"]}


# ----------------------------------------------------------------------------------- measurement model (eq. 30)


def test_measure_is_the_true_derivative_chain_when_the_stiffness_is_right():
    p = TwoMass(m1=1.3, m2=0.7, k=2.1)
    rng = np.random.default_rng(3)
    x = rng.normal(size=(5, 4))
    u = rng.normal(size=5)
    xdot = x @ p.a.T + np.outer(u, p.b[:, 0])
    y, ydot = p.measure(x, 2.1), p.measure(xdot, 2.1)
    np.testing.assert_allclose(ydot[:, :3], y[:, 1:], rtol=1e-12, atol=1e-14)  # a derivative chain
    # eq. 28: x2'''' = -k (m1 + m2)/(m1 m2) x2'' + k/(m1 m2) u
    expect = -2.1 * 2.0 / (1.3 * 0.7) * y[:, 2] + p.nominal_input_gain(2.1) * u
    np.testing.assert_allclose(ydot[:, 3], expect, rtol=1e-12)


@pytest.mark.parametrize("k_true", [0.4, 3.5])
def test_measure_uses_the_nominal_stiffness_and_keeps_the_input_gain_nominal(k_true):
    p = TwoMass(k=k_true)
    x = np.array([0.3, -0.2, 0.5, 0.1])
    y = p.measure(x, 1.0)
    true_acc = (p.a @ x)[3]
    assert y[2] == pytest.approx(true_acc / k_true)  # reconstructed x2'' = (k_nom/k) x2''
    # the gain from u to d/dt of the reconstructed x2''' is k_nom/(m1 m2) whatever k is
    gain = p.measure(p.b[:, 0], 1.0)[3]
    assert gain == pytest.approx(p.nominal_input_gain(1.0)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="states"):
        p.measure(np.zeros(3))
    with pytest.raises(ValueError, match="k_nominal"):
        p.measure(x, 0.0)


# ----------------------------------------------------------------------------------- two-mass, Fig. 9


def test_two_mass_cases_are_complete(two_mass):
    cases = _tm_cases(two_mass)
    assert set(cases) == {(m, p, k) for m, p in tm_demo.SCHEMES for k in K_FIG9}
    assert two_mass["parameters"]["B"] == 1.0 and two_mass["t_end"] == 40.0 and two_mass["dt"] == 1e-3


@pytest.mark.parametrize("scheme", tm_demo.SCHEMES)
def test_both_methods_stable_at_the_four_stiffnesses(two_mass, scheme):
    cases = _tm_cases(two_mass)
    for k in K_FIG9:
        c = cases[(*scheme, k)]
        assert c["stable"], c
        assert c["final_error"] < 1e-3, c
        assert c["settling_time"] is not None and c["settling_time"] < 30.0, c
        assert c["peak_u"] <= 1.0 + 1e-12
        assert c["overshoot"] < 0.15, c  # k = 0.4 overshoots ~12 %, the others far less
    nominal = cases[(*scheme, 1.0)]
    assert nominal["final_error"] < 1e-9 and nominal["overshoot"] < 3e-3


def test_to_control_is_free_of_the_shaper_jumps(two_mass):
    cases = _tm_cases(two_mass)
    predicted = two_mass["parameters"]["predicted_to_max_du"]
    assert predicted == pytest.approx((1.0 / 0.1 + 0.0 + 3.0) * 0.0125)
    for k in K_FIG9:
        to = cases[("TO-SMCPE", "jerk-limited", k)]
        si = cases[("SI-SMCPE", "zv^4", k)]
        # the jerk-limited reference's largest jump is the derived (k/eps + P + C2) J / B, at any true k
        assert to["max_du"] == pytest.approx(predicted, rel=0.02)
        assert to["max_du"] < si["max_du"] / 5.0
        assert to["peak_u"] < 0.25 < 0.9 < si["peak_u"]
        # SI's largest jump comes with one of the shaper's impulses (split delays: within a sample)
        times = np.array(two_mass["parameters"]["shaper"]["times"])
        assert np.min(np.abs(times - si["max_du_time"])) <= 2e-3


def test_bang_bang_to_jumps_at_the_switch_as_the_paper_says(two_mass):
    # Jalili & Olgac (1998), sec. 4.2.4: TO-SMCPE's control jumps at t_s/2 and t_s because eq. 29 uses xd''; this is why the
    # demo's primary TO profile is jerk-limited
    ts = tm_demo.trajectory("bang-bang").duration
    for k in K_FIG9:
        c = _tm_cases(two_mass)[("TO-SMCPE", "bang-bang", k)]
        assert c["max_du"] > 0.9
        assert c["max_du_time"] == pytest.approx(ts / 2, abs=2e-3)


def test_to_and_si_settle_in_about_the_same_time(two_mass):
    cases = _tm_cases(two_mass)
    for k in K_FIG9:
        ratio = cases[("TO-SMCPE", "jerk-limited", k)]["settling_time"] / cases[("SI-SMCPE", "zv^4", k)]["settling_time"]
        assert 0.7 < ratio < 1.35, (k, ratio)


@pytest.mark.parametrize("method", ["TO-SMCPE", "SI-SMCPE"])
def test_stable_range_is_wider_than_h_infinity(two_mass, method):
    s = two_mass["sweep"][method]
    lo, hi = s["stable_range"]
    assert lo <= 0.4 and hi >= 3.5  # contains the paper's Fig. 9 cases
    assert lo < 0.44 and hi > 3.27 and (hi - lo) > (3.27 - 0.44)
    assert 0.25 < lo < 0.35 and 8.0 < hi < 16.0  # where the demo's tuning puts the ends (see its docstring)
    assert not s["open_low"] and not s["open_high"]
    for end, (a, b) in s["brackets"].items():
        assert b / a == pytest.approx(1.0, abs=0.011), end  # bisected to 1 % in k
    ks, stable = np.array(s["k"]), np.array(s["stable"])
    assert np.all(stable[(ks >= lo) & (ks <= hi)])
    # the grid points just outside the range are not stable (the range is a maximal run around k = 1)
    assert not stable[ks < lo][-1] and not stable[ks > hi][0]


def test_sweep_failure_modes_match_the_derivation():
    # low end: bounded and converging, only too slow for 40 s; high end: a limit cycle at the actuator limits
    _, slow, _, faulted = tm_demo.simulate("TO-SMCPE", 0.1)
    assert not faulted and not tm_demo.is_stable(slow, tm_demo.DT)
    assert np.max(np.abs(slow[:, :2])) < 2.0
    _, slow_long, _, _ = tm_demo.simulate("TO-SMCPE", 0.1, t_end=120.0)
    assert tm_demo.tail_error(slow_long[:, 1], tm_demo.DT) < tm_demo.TOLERANCE
    _, stiff, u, _ = tm_demo.simulate("TO-SMCPE", 20.0)
    assert not tm_demo.is_stable(stiff, tm_demo.DT)
    assert np.mean(np.abs(u[-10000:]) > 0.999) > 0.5


def test_stiffness_sweep_on_a_coarse_grid(capsys):
    r = tm_demo.stiffness_sweep("SI-SMCPE", [0.15, 0.4, 1.0, 3.5, 20.0], refine=False, progress=True)
    assert r["stable"] == [False, True, True, True, False]
    assert r["stable_range"] == [0.4, 3.5]
    assert r["brackets"] == {"low": [0.15, 0.4], "high": [3.5, 20.0]}
    assert r["runs"] == 5
    out, err = capsys.readouterr()
    assert out == "" and "stiffness sweep SI-SMCPE" in err and "5/" in err  # progress on stderr only
    with pytest.raises(ValueError, match="method"):
        tm_demo.stiffness_sweep("H-infinity", [0.5, 1.0])
    with pytest.raises(ValueError, match="k_values"):
        tm_demo.stiffness_sweep("TO-SMCPE", [1.0, 0.5])
    with pytest.raises(ValueError, match="k_values"):
        tm_demo.stiffness_sweep("TO-SMCPE", [20.0, 30.0], refine=False)  # nothing stable near nominal


def test_stability_definition_edges():
    x = np.zeros((3001, 4))
    x[:, 1] = 1.0
    assert tm_demo.is_stable(x, 1e-3)
    assert not tm_demo.is_stable(x, 1e-3, faulted=True)
    y = x.copy()
    y[-1500, 1] = 1.0 + 2 * tm_demo.TOLERANCE  # inside the final 2 s: not converged
    assert not tm_demo.is_stable(y, 1e-3)
    y = x.copy()
    y[0, 1] = 1.0 + 2 * tm_demo.TOLERANCE  # before the final 2 s: irrelevant
    assert tm_demo.is_stable(y, 1e-3)
    y = x.copy()
    y[10, 0] = tm_demo.BOUND * 1.01
    assert not tm_demo.is_stable(y, 1e-3)
    y[10, 0] = math.nan
    assert not tm_demo.is_stable(y, 1e-3)


# ----------------------------------------------------------------------------------- hub-beam, Figs. 4-5


def _hb_to(metrics):
    return {c["gamma"]: c for c in metrics["cases"] if c["method"] == "TO-SMCPE"}


def _hb_si(metrics):
    return {c["design"]: c for c in metrics["cases"] if c["method"] == "SI-SMCPE"}


def test_hub_beam_cases_are_complete(hub_beam):
    assert set(_hb_to(hub_beam)) == {0.0, 1.0, 10.0, 100.0}
    assert set(_hb_si(hub_beam)) == {"linear-modes", "clamped-free"}
    assert all(c["gamma"] is None for c in _hb_si(hub_beam).values())


def test_hub_beam_to_matches_the_prototype_figures(hub_beam):
    to = _hb_to(hub_beam)
    # the demo's published prototype numbers (Fig. 4 set-up): overshoot 0.38 / 0.14 / 0.01 %, residual
    # ~1070 / 490 / 42 mm for gamma 1 / 10 / 100
    for gamma, overshoot_pct, tol_pct, residual_mm in ((1.0, 0.38, 0.03, 1070), (10.0, 0.14, 0.02, 490),
                                                       (100.0, 0.01, 0.005, 42)):
        c = to[gamma]
        assert 100 * c["overshoot"] == pytest.approx(overshoot_pct, abs=tol_pct), gamma
        assert 1000 * c["residual_tip_vibration"] == pytest.approx(residual_mm, rel=0.05), gamma
        assert c["residual_tip_peak_to_peak"] == pytest.approx(2 * c["residual_tip_vibration"])
        assert c["final_error"] < 5e-3
    ts = {g: 2 * math.sqrt(g * 4.075e-3 * (math.pi / 2)) for g in (1.0, 10.0, 100.0)}
    for g, t in ts.items():
        assert to[g]["reference_duration"] == pytest.approx(t, rel=1e-9)


def test_hub_beam_overshoot_torque_and_vibration_fall_with_gamma(hub_beam):
    to = _hb_to(hub_beam)
    assert to[1.0]["overshoot"] > to[10.0]["overshoot"] > to[100.0]["overshoot"]
    assert to[1.0]["peak_torque"] > to[10.0]["peak_torque"] > to[100.0]["peak_torque"]
    # Jalili & Olgac (1998), Fig. 4: gamma = 100 is the best of the four in overshoot, control effort and beam vibration
    for key in ("overshoot", "peak_torque", "residual_tip_vibration", "max_du"):
        assert to[100.0][key] < 0.25 * min(to[g][key] for g in (0.0, 1.0, 10.0)), key
    # time-optimal gamma = 1 saturates the actuator; TO's largest jump is ~2 M / gamma (the jump of xd'')
    assert to[1.0]["peak_torque"] == pytest.approx(1.0)
    for g in (10.0, 100.0):
        assert to[g]["max_du"] == pytest.approx(2.0 / g, rel=0.1)


def test_hub_beam_gamma_1_is_beyond_the_model(hub_beam):
    to = _hb_to(hub_beam)
    # the plant softens with theta'^2 and has no stiffening: at gamma = 1 mode 1 goes transiently unstable
    assert to[1.0]["peak_softening"] > 1.0 and to[1.0]["peak_hub_rate"] > 12.7
    assert to[1.0]["residual_tip_vibration"] > 1.0  # > 1 m on a 0.575 m beam: the model's number
    assert to[100.0]["peak_softening"] < 0.05


def test_hub_beam_to_beats_si(hub_beam):
    to = _hb_to(hub_beam)[hb_demo.GAMMA_VS_SI]
    si = _hb_si(hub_beam)["linear-modes"]
    # Jalili & Olgac (1998), Fig. 5 / conclusions: the SI torque jumps at each impulse, TO's does not; TO leaves less vibration
    assert to["max_du"] < si["max_du"] / 3
    assert to["residual_tip_vibration"] < si["residual_tip_vibration"] / 3
    assert to["peak_torque"] < si["peak_torque"] / 3
    assert si["overshoot"] < 2e-3 and si["final_error"] < 5e-3
    # ...at the price of time: the shaped step is done long before the gamma = 100 profile
    assert si["reference_duration"] < 0.25 * to["reference_duration"]
    sh = shaping.convolve(*[shaping.zv(w) for w in hub_beam["parameters"]["linear_modes"]])
    assert si["reference_duration"] == pytest.approx(sh.duration + 2 * hub_beam["dt"])
    # diagnostic: under the tight hub loop the beam acts clamped, so a clamped-free design leaves far less
    assert _hb_si(hub_beam)["clamped-free"]["residual_tip_vibration"] < si["residual_tip_vibration"] / 3


# ----------------------------------------------------------------------------------- plots


@pytest.mark.parametrize("name", ["two-mass", "hub-beam"])
def test_plots_are_written(name):
    png = _demo_cache.plot(name)  # written by the same (only) run of the demo
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_two_mass_cases_follow_the_issue_schema(two_mass):
    keys = [(c["method"], c["k"]) for c in two_mass["cases"]]
    assert sorted(keys) == sorted((m, k) for m in ("TO-SMCPE", "SI-SMCPE") for k in (0.4, 0.7, 1.0, 3.5))
    for c in two_mass["cases"] + two_mass["variants"]:
        assert {"method", "k", "final_error", "overshoot", "settling_time", "peak_u", "max_du"} <= set(c)
    assert {c["profile"] for c in two_mass["variants"]} == {"bang-bang"}
