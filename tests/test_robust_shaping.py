"""Robust time-optimal and time-energy-optimal shaping (Xu & Meckl eq. 6, 14-19) on the PZT scanner's linear part."""

from __future__ import annotations

import numpy as np
import pytest

from flexctl import robust_shaping as rs
from flexctl import shaping
from flexctl.papers import stm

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


# -- every designer over the whole finite range of frequencies (issue 20) ----------------------------------------

_DBL_MAX = float(np.finfo(np.float64).max)
_TINY = float(np.finfo(np.float64).tiny)
ZETA = 0.05
#: from the smallest subnormal to the largest float, and the issue's 1e-100, 1e-10, 1e10, 1e100, 1e160
with np.errstate(over="ignore"):
    WIDE_WN = sorted({*np.geomspace(5e-324, _DBL_MAX, 13).tolist(), 1e-100, 1e-10, 1e10, 1e100, 1e160, 1e300,
                      _DBL_MAX})
#: the contract of the designs (module docstring): each constraint row, scaled to unit norm and taken in units of
#: ``u_max``, is met to 1e-7 (SLSQP's result is accepted by that test, HiGHS's vertex by its own 1e-7 feasibility)
CONTRACT = 1e-7


def one_mode(wn, form):
    """One mode ``wn``, damping ZETA, unit DC gain: in modal form (representable wherever ``wn`` is) or in
    companion form (``wn^2`` in ``a`` and ``b``: not finite beyond 1.3e154, rounded below 1.5e-154)."""
    s = np.sqrt(1.0 - ZETA**2)
    if form == "modal":
        return (np.array([[-ZETA * wn, s * wn], [-s * wn, -ZETA * wn]]), np.array([[0.0], [wn]]),
                np.array([[-1.0 / s, 0.0]]))
    with np.errstate(over="ignore", under="ignore"):
        return (np.array([[0.0, 1.0], [-wn * wn, -2.0 * ZETA * wn]]), np.array([[0.0], [wn * wn]]),
                np.array([[1.0, 0.0]]))


def violation(model, x0, xf, d):
    """Largest violation of the design's constraints in the contract's unit (rows of unit norm, ``u / u_max``)."""
    z0, zf = model.augmented_state(x0, "x0"), model.augmented_state(xf, "xf")
    aeq, beq = model.lifted(d.n), zf - model.power(d.n) @ z0
    big = np.max(np.abs(aeq), axis=1)
    norm = big * np.linalg.norm(aeq / big[:, None], axis=1)
    an, bn = aeq / norm[:, None], beq / norm / U_ONE
    v = d.u / U_ONE
    return max(float(np.max(np.abs(an @ v - bn) / (1.0 + np.abs(bn)))), float(np.max(np.abs(v))) - 1.0)


U_ONE = 2.0  # the actuator limit; the move is to the rest state of u = 1


def designs(plant, dt):
    """(label, model, design) of every public designer on a rest-to-rest move of ``plant`` at ``dt``."""
    xf = rs.RobustModel(plant, dt).equilibrium(1.0)
    x0 = np.zeros(2)
    out = []
    for order, method in ((0, "augment"), (1, "augment"), (1, "derivative"), (2, "augment")):
        d = rs.robust_time_optimal(plant, x0, xf, U_ONE, dt, order=order, method=method)
        out.append((f"time_optimal order {order} {method}", rs.RobustModel(plant, dt, order, method), d))
    model = rs.RobustModel(plant, dt, 1)
    n1 = out[1][2].n
    out.append(("energy_optimal", model, rs.energy_optimal(plant, x0, xf, U_ONE, dt, n1 + 3, order=1)))
    r, u = rs.least_squares_residual(plant, x0, xf, U_ONE, dt, n1, order=1)
    out.append(("least_squares", model, rs.Design(u, n1, r, -1, 1)))
    return x0, xf, out


UNIT = designs(one_mode(1.0, "modal"), 0.2 * np.pi)


@pytest.mark.parametrize("form", ["modal", "companion"])
def test_every_designer_meets_its_constraints_at_every_frequency(form):
    """A mode enters the design only as ``wn dt`` (the balanced unit of ``robust_shaping._balanced``), so at
    ``dt`` one tenth of the mode's period every designer gives the design of ``wn = 1`` at every ``wn`` whose
    plant and ``dt`` are floats: the same ``N`` (``N - 1`` infeasible) and its constraints met to the contract.
    Refused only when the plant itself is not a stable float plant (the companion form's ``wn^2`` overflows or
    underflows below the normal range), naming ``plant``; never a numpy or scipy message."""
    for wn in WIDE_WN:
        plant = one_mode(wn, form)
        with np.errstate(over="ignore"):
            dt = 0.2 * np.pi / wn
        representable = np.isfinite(dt) and (form == "modal" or _TINY <= wn * wn < np.inf)
        try:
            x0, xf, got = designs(plant, dt if np.isfinite(dt) else _DBL_MAX)
        except ValueError as exc:
            assert not representable, (wn, str(exc))
            assert str(exc).split(":")[0] in ("plant", "dt", "n_max"), (wn, str(exc))
            continue
        for (label, model, d), (_, _, unit) in zip(got, UNIT[2]):
            assert violation(model, x0, xf, d) <= CONTRACT, (wn, label)
            if representable:
                assert d.n == unit.n, (wn, label)
            if label.startswith("time_optimal"):
                assert d.status_below == rs.LP_INFEASIBLE, (wn, label)
        # the order-0 design's state is the physical one: simulated, each component of x(N) - xf is within the
        # contract on its row, |r_i| <= CONTRACT (|row_i| u_max + |beq_i|) (the simulation's rounding, N eps of
        # those, is far below)
        model, d = got[0][1], got[0][2]
        err = rs.final_state_error(plant, d.u, dt if np.isfinite(dt) else _DBL_MAX, u_after=1.0)
        rows, beq = model.lifted(d.n), xf - model.power(d.n) @ x0
        assert np.all(np.abs(err) <= CONTRACT * (np.linalg.norm(rows, axis=1) * U_ONE + np.abs(beq))), wn
