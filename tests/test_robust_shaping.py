"""Robust time-optimal and time-energy-optimal shaping (Xu & Meckl eq. 6, 14-19) on the PZT scanner's linear part."""

from __future__ import annotations

import numpy as np
import pytest

from flexctl import robust_shaping as rs
from flexctl import shaping, stm

DT, U_MAX = 2e-4, 50.0
PLANT = stm.linear_pzt()
UF = 5.0 / PLANT.dc_gain  # a 5 um rest-to-rest move
XF = rs.RobustModel(PLANT, DT).equilibrium(UF)
X0 = np.zeros(4)


def _design(order, method="augment"):
    return rs.robust_time_optimal(PLANT, X0, XF, U_MAX, DT, order=order, method=method)


DESIGNS = {order: _design(order) for order in (0, 1, 2)}


def test_reexported_from_shaping():
    assert shaping.robust_time_optimal is rs.robust_time_optimal
    assert shaping.energy_optimal is rs.energy_optimal


@pytest.mark.parametrize("order", [0, 1, 2])
def test_n_minus_one_is_infeasible_by_the_solver(order):
    d = DESIGNS[order]
    assert d.status_below == rs.LP_INFEASIBLE
    m = rs.RobustModel(PLANT, DT, order)
    z0, zf = m.augmented_state(X0, "x0"), m.augmented_state(XF, "xf")
    below = rs.lp(*rs._problem(m, z0, zf, d.n - 1, U_MAX, None, X0)[:3])
    assert below.status == rs.LP_INFEASIBLE
    # eq. 6 by lsq_linear: zero residual at N, clearly not at N - 1
    r_n, _ = rs.least_squares_residual(PLANT, X0, XF, U_MAX, DT, d.n, order)
    r_below, _ = rs.least_squares_residual(PLANT, X0, XF, U_MAX, DT, d.n - 1, order)
    assert r_n < 1e-9 * np.linalg.norm(XF) and r_below > 1e-3 * np.linalg.norm(XF)
    assert np.max(np.abs(d.u)) <= U_MAX * (1 + 1e-9)
    assert d.residual < 1e-9 * np.linalg.norm(XF)
    # the design reaches the physical target
    assert np.linalg.norm(rs.final_state_error(PLANT, d.u, DT, u_after=UF)) < 1e-8 * np.linalg.norm(XF)


def test_robustness_costs_time():
    assert DESIGNS[0].n < DESIGNS[1].n < DESIGNS[2].n


@pytest.mark.parametrize("order", [0, 1, 2])
def test_residual_vibration_grows_like_dw_to_the_order_plus_one(order):
    d = DESIGNS[order]
    dw = np.array([1e-3, 2e-3, 4e-3, 8e-3])
    for sign in (+1, -1):
        r = [np.linalg.norm(rs.final_state_error(stm.linear_pzt(1 + sign * e), d.u, DT, u_after=UF)) for e in dw]
        slope = np.polyfit(np.log(dw), np.log(r), 1)[0]
        assert slope == pytest.approx(order + 1, abs=0.1)


@pytest.mark.parametrize("order", [1, 2])
def test_augmented_and_derivative_forms_agree(order):
    a, b = _design(order, "augment"), _design(order, "derivative")
    assert a.n == b.n and b.status_below == rs.LP_INFEASIBLE
    # the energy optimum is unique: both forms give the same input
    n = a.n + 4
    ea = rs.energy_optimal(PLANT, X0, XF, U_MAX, DT, n, order=order, method="augment")
    eb = rs.energy_optimal(PLANT, X0, XF, U_MAX, DT, n, order=order, method="derivative")
    assert np.max(np.abs(ea.u - eb.u)) < 1e-6 * U_MAX


def test_energy_optimal_trades_time_for_energy():
    d = DESIGNS[1]
    energies = [float(d.u @ d.u)]
    for n in (d.n + 2, d.n + 5, d.n + 10):
        e = rs.energy_optimal(PLANT, X0, XF, U_MAX, DT, n, order=1)
        assert np.linalg.norm(rs.final_state_error(PLANT, e.u, DT, u_after=UF)) < 1e-8 * np.linalg.norm(XF)
        energies.append(float(e.u @ e.u))
    assert all(b < a for a, b in zip(energies, energies[1:]))
    with pytest.raises(ValueError, match="^n_steps"):
        rs.energy_optimal(PLANT, X0, XF, U_MAX, DT, d.n - 1, order=1)


def test_tracking_constraints_hold_and_cost_time():
    d0 = DESIGNS[0]
    samples = list(range(3, 8))
    yd = 0.6 * (np.arange(3, 8) - 2)  # a slower ramp than the time-optimal move's rise
    e_t = 0.2
    d = rs.robust_time_optimal(PLANT, X0, XF, U_MAX, DT, track=(samples, yd, e_t))
    assert d.n > d0.n and d.status_below == rs.LP_INFEASIBLE
    assert np.linalg.norm(rs.final_state_error(PLANT, d.u, DT, u_after=UF)) < 1e-8 * np.linalg.norm(XF)
    y = stm.simulate(d.u, 1.0, tail=0)
    assert np.all(np.abs(y[samples] - yd) <= e_t + 1e-7)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="^order"):
        rs.robust_time_optimal(PLANT, X0, XF, U_MAX, DT, order=5)
    with pytest.raises(ValueError, match="^method"):
        rs.robust_time_optimal(PLANT, X0, XF, U_MAX, DT, method="nope")
    with pytest.raises(ValueError, match="^x0"):  # robust designs start from rest
        rs.robust_time_optimal(PLANT, np.array([1.0, 0.5, 0.0, 0.0]), XF, U_MAX, DT, order=1)
    with pytest.raises(ValueError, match="^u_max"):
        rs.robust_time_optimal(PLANT, X0, XF, -1.0, DT)
    with pytest.raises(ValueError, match="^n_max"):
        rs.robust_time_optimal(PLANT, X0, XF, U_MAX, DT, n_max=3)


def test_a_plant_with_a_real_pole_as_a_tuple():
    """(a, b, c) with a real pole (kept at multiplicity one) and one oscillatory mode (robustified)."""
    w, z, p = 2 * np.pi * 200.0, 0.05, 900.0
    a = np.array([[0.0, 1.0, 0.0], [-w * w, -2 * z * w, w * w], [0.0, 0.0, -p]])
    b = np.array([[0.0], [0.0], [p]])
    c = np.array([[1.0, 0.0, 0.0]])
    plant = (a, b, c)
    xf = rs.RobustModel(plant, 1e-4).equilibrium(1.0)
    designs = {m: rs.robust_time_optimal(plant, np.zeros(3), xf, 2.0, 1e-4, order=1, method=m)
               for m in ("augment", "derivative")}
    assert designs["augment"].n == designs["derivative"].n
    assert rs.RobustModel(plant, 1e-4, order=2).nz == 3 + 2 * 2  # two repeated copies of the one pair

    def scaled(s):
        ws = w * s
        return (np.array([[0.0, 1.0, 0.0], [-ws * ws, -2 * z * ws, ws * ws], [0.0, 0.0, -p]]), b, c)

    dw = np.array([1e-3, 2e-3, 4e-3])
    r = [np.linalg.norm(rs.final_state_error(scaled(1 + e), designs["augment"].u, 1e-4, u_after=1.0)) for e in dw]
    assert np.polyfit(np.log(dw), np.log(r), 1)[0] == pytest.approx(2.0, abs=0.1)
