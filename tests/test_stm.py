"""STM scan profiles (Xu & Meckl Table II, Fig. 7) and the Fig. 8 closed loop on the PZT scanner."""

from __future__ import annotations

import numpy as np
import pytest

import _demo_cache
from flexctl.papers import stm
from flexctl.papers.demos import stm_scan

pytestmark = pytest.mark.slow  # the STM demos run once each through the command line (tests/_demo_cache.py)


@pytest.fixture(scope="module")
def table():
    return {r["profile"]: r for r in _demo_cache.metrics("stm-scan")["rows"]}


def test_table_ii_schema(table):
    m = _demo_cache.metrics("stm-scan")
    assert set(m) == {"rows", "energy"}
    assert list(table) == ["non-robust", "1st-order", "2nd-order", "combined"]
    assert all(set(r) == {"profile", "cycle_ms", "e_t_um", "e_r_um", "seed_cycle_ms", "seed_e_t_um",
                          "seed_e_r_um"} for r in table.values())
    assert [e["k_r"] for e in m["energy"]] == [18, 20, 22]
    assert all(set(e) == {"k_r", "peak_oscillation_um"} for e in m["energy"])


def test_table_ii_ordering(table):
    c = {k: r["cycle_ms"] for k, r in table.items()}
    et = {k: r["e_t_um"] for k, r in table.items()}
    er = {k: r["e_r_um"] for k, r in table.items()}
    # cycle time: robustness costs time; the combined profile sits between 1st and 2nd order
    assert c["non-robust"] < c["1st-order"] < c["combined"] < c["2nd-order"]
    # e_t: set by the tracking section alone, which the combined profile shares with the 1st-order one
    assert et["non-robust"] > et["1st-order"] > et["2nd-order"]
    assert et["combined"] == pytest.approx(et["1st-order"], rel=1e-6)
    # e_r: set by the return; the combined profile's 2nd-order return brings it to the 2nd-order level
    assert er["non-robust"] > er["1st-order"] > er["combined"] >= er["2nd-order"]
    assert er["combined"] < 0.5 * er["1st-order"]


def test_table_ii_magnitudes(table):
    """Stated tolerances: cycle times within 15 %, e_t within a factor 2 and e_r within a factor 2.1 of the seed
    (D = 5 um and |u| <= 50 V are reconstructions of values not legible in the paper; see the README)."""
    for r in table.values():
        assert r["cycle_ms"] == pytest.approx(r["seed_cycle_ms"], rel=0.15), r
        assert 0.5 < r["e_t_um"] / r["seed_e_t_um"] < 2.0, r
        assert 1 / 2.1 < r["e_r_um"] / r["seed_e_r_um"] < 2.1, r
    # a cycle is a whole number of 0.2 ms samples, and the scan takes 25 of them
    for r in table.values():
        assert r["cycle_ms"] / 0.2 == pytest.approx(round(r["cycle_ms"] / 0.2), abs=1e-9)


def test_energy_family_reduces_the_in_maneuver_oscillation():
    osc = [e["peak_oscillation_um"] for e in _demo_cache.metrics("stm-scan")["energy"]]
    assert osc[0] > osc[1] > osc[2] > 0.0
    assert osc[2] < 0.5 * osc[0]


@pytest.mark.parametrize("name", list(stm.PROFILES))
def test_profiles_track_the_scan_speed_and_return_to_rest(name):
    p = stm.scan_profile(*stm.PROFILES[name])
    assert p.ns == 25 and p.y_t >= 0.0
    assert np.max(np.abs(stm.scan_velocity(p) - stm.V_D)) < stm.V_TOL
    y = stm.simulate(p.u, 1.0)
    assert np.max(np.abs(y[p.n:])) < 1e-9  # nominal: no residual vibration
    assert np.max(np.abs(p.u)) <= stm.U_MAX * (1 + 1e-9)
    # the perturbed errors vanish at the nominal frequencies
    e_t, e_r = stm.errors(p, 1.0)
    assert e_t < 1e-9 and e_r < 1e-9


@pytest.mark.parametrize("orders", [(0, 0), (1, 1)])
def test_eq18_grid_search_finds_no_faster_cycle(orders):
    p = stm.scan_profile(*orders)
    grid = np.concatenate([np.linspace(0.0, 3.0, 7), [p.y_t]])
    found = stm.eq18_grid_search(*orders, grid)
    totals = [n1 + n2 for _, n1, n2 in found]
    assert min(totals) == p.n1 + p.n2  # the joint solve's minimum is the iteration's
    assert totals[-1] == p.n1 + p.n2  # reached at the chosen y(T)


def test_energy_return_keeps_the_time_optimal_start():
    a = stm.scan_profile(1, 1)
    b = stm.scan_profile(1, 1, return_steps=22)
    assert (b.n1, b.u_t) == (a.n1, a.u_t) and b.n2 == 22
    np.testing.assert_array_equal(a.u[: a.n1 + a.ns], b.u[: b.n1 + b.ns])
    assert np.max(np.abs(stm.simulate(b.u, 1.0)[b.n:])) < 1e-9


def test_closed_loop_demo_numbers():
    m = _demo_cache.metrics("stm-closed-loop")
    assert set(m) == {"scan_error_um", "transition_peak_um"}
    # the large errors are in the transitions, which the scan does not use (the paper's Fig. 9)
    assert m["scan_error_um"] < 0.3 * m["transition_peak_um"]
    # within 5x of the paper's 0.07 um (README: the gain change of the K-fixed perturbation dominates)
    assert 0.07 / 5 < m["scan_error_um"] < 0.07 * 5


def test_closed_loop_core_equals_reference_and_beats_the_open_loop():
    core = stm.closed_loop(impl="core")
    ref = stm.closed_loop(impl="reference")
    np.testing.assert_allclose(core["y"], ref["y"], rtol=0, atol=1e-9)
    scan, _ = stm.closed_loop_errors(core)
    open_scan, _ = stm.closed_loop_errors(stm.closed_loop(impl="core", feedback=False))
    assert scan < 0.25 * open_scan
    # the cancellation error model: the identified loop is 10 % narrower (14.1 V vs 15.7 V); the error peaks at
    # about half that difference plus the CNIA tolerance
    assert 0.5 < core["cancellation_error"] < 1.5


def test_closed_loop_without_errors_is_at_the_cnia_tolerance():
    r = stm.closed_loop(scale=1.0, cancellation=0.0, impl="core")
    scan, _ = stm.closed_loop_errors(r)
    # the CNIA's 0.2 V tolerance through the DC gain 0.19 um/V; its sample-to-sample steps also ring the 242 Hz
    # mode (damping 0.008), so allow 3x the DC equivalent
    assert scan < 3 * 0.2 * stm.linear_pzt().dc_gain
    assert r["cancellation_error"] <= 0.2 + 1e-9


def test_closed_loop_is_robust_to_both_signs_of_the_frequency_error():
    for scale in (0.9, 1.1):
        scan, peak = stm.closed_loop_errors(stm.closed_loop(scale=scale, impl="core"))
        open_scan, _ = stm.closed_loop_errors(stm.closed_loop(scale=scale, impl="core", feedback=False))
        assert scan < 0.35 and scan < 0.2 * open_scan and scan < peak


def test_demo_seed_table_is_the_papers():
    assert stm_scan.SEED["combined"] == (13.4, 0.025, 0.04) and stm_scan.SEED["non-robust"] == (8.4, 0.18, 1.37)


@pytest.mark.parametrize("name, order", [("non-robust", 0), ("1st-order", 1), ("2nd-order", 2)])
def test_scan_errors_grow_like_dw_to_the_order_plus_one(name, order):
    p = stm.scan_profile(*stm.PROFILES[name])
    dw = np.array([1e-3, 2e-3, 4e-3, 8e-3])
    e = np.array([stm.errors(p, 1.0 + x) for x in dw])
    for col in (0, 1):  # e_t (tracking section) and e_r (return)
        assert np.polyfit(np.log(dw), np.log(e[:, col]), 1)[0] == pytest.approx(order + 1, abs=0.1)
