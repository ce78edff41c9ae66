"""flexctl.reference.Smcpe against hand-computed values of the law (Jalili & Olgac 1998, eq. 9-15).

The numbers below were worked out on paper from the equations, not by running either implementation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flexctl.reference import Smcpe


def second_order(**kw) -> Smcpe:
    """M = 1, N = 2, s = e' + 2 e, P = 3, k = 0.5, eps = 0.1, B = 4, dt = 0.01."""
    args = dict(dt=0.01, surface=[2.0], P=3.0, k=0.5, eps=0.1, B=4.0, u_min=-100.0, u_max=100.0)
    args.update(kw)
    return Smcpe(**args)


# -- the law, step by step ---------------------------------------------------------------------------------------
def test_first_step_full_law_with_zero_estimate():
    c = second_order()
    assert (c.M, c.N) == (1, 2)
    # e = (0.3, -0.2); s = -0.2 + 2 * 0.3 = 0.4; sat(4) = 1; xi = 2 * (-0.2) = -0.4; Psi_hat = 0
    # v = -3 * 0.4 - 0.5 * 1 - 0 + 1 - (-0.4) = -0.3;  u = -0.3 / 4
    u = c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    assert u.shape == (1,)
    assert u[0] == pytest.approx(-0.075, rel=1e-14)
    assert c.s[0] == pytest.approx(0.4, rel=1e-14)
    assert c.perturbation[0] == 0.0
    assert not c.fault and c.fault_count == 0


def test_second_step_backward_difference_estimate():
    c = second_order()
    c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    # eq. 15: x''_hat = (-0.1 - (-0.2)) / 0.01 = 10;  eq. 9: Psi_hat = 10 - 4 * (-0.075) = 10.3
    # e = (0.31, -0.1); s = -0.1 + 0.62 = 0.52; xi = -0.2
    # v = -3 * 0.52 - 0.5 - 10.3 + 1 + 0.2 = -11.16;  u = -2.79
    u = c.step([0.31, -0.1], [0.0, 0.0, 1.0])
    assert c.perturbation[0] == pytest.approx(10.3, rel=1e-12)
    assert c.s[0] == pytest.approx(0.52, rel=1e-14)
    assert u[0] == pytest.approx(-2.79, rel=1e-12)
    np.testing.assert_array_equal(c.u, u)


def test_actuator_clamp_and_the_applied_input_in_the_estimate():
    c = second_order(u_min=-1.0, u_max=1.0)
    assert c.step([0.3, -0.2], [0.0, 0.0, 1.0])[0] == pytest.approx(-0.075, rel=1e-14)
    assert c.step([0.31, -0.1], [0.0, 0.0, 1.0])[0] == -1.0  # -2.79 clamped
    # Psi_hat = (0 - (-0.1)) / 0.01 - 4 * (-1) = 14 (the applied -1, not -2.79); e = 0, s = 0, xi = 0
    # v = -14 + x_d'' = 0 with x_d'' = 14  ->  u = 0 exactly (with -2.79 fed back it would be clamped to -1)
    u = c.step([0.0, 0.0], [0.0, 0.0, 14.0])
    assert c.perturbation[0] == pytest.approx(14.0, rel=1e-12)
    assert u[0] == pytest.approx(0.0, abs=1e-12)
    # asymmetric limits
    d = second_order(u_min=-0.01, u_max=5.0)
    assert d.step([0.3, -0.2], [0.0, 0.0, 1.0])[0] == -0.01


def test_boundary_layer():
    # P = 0, k = 2, eps = 0.5, B = 1: inside the layer sat(s/eps) = s/eps, outside sign(s)
    c = Smcpe(0.01, [2.0], 0.0, 2.0, 0.5, 1.0, -10.0, 10.0)
    # s = 0 + 2 * 0.1 = 0.2 -> sat = 0.4 -> u = -0.8
    assert c.step([0.1, 0.0], [0.0, 0.0, 0.0])[0] == pytest.approx(-0.8, rel=1e-14)
    for x0, want in ((1.0, -2.0), (-1.0, 2.0), (0.25, -2.0), (-0.2, 1.6)):  # s = 2 x0; |s| = 0.5 is the edge
        c.reset()
        assert c.step([x0, 0.0], [0.0, 0.0, 0.0])[0] == pytest.approx(want, rel=1e-14), x0


def test_first_order_coordinate_empty_surface():
    # N = 1: s = e, xi = 0, x^(N-1) = x itself
    c = Smcpe(0.1, [], 2.0, 1.0, 1.0, 2.0, -10.0, 10.0)
    assert (c.M, c.N) == (1, 1)
    # e = 0.3: v = -0.6 - 0.3 + 3 = 2.1, u = 1.05
    assert c.step([0.5], [0.2, 3.0])[0] == pytest.approx(1.05, rel=1e-14)
    # Psi_hat = (0.6 - 0.5) / 0.1 - 2 * 1.05 = -1.1; e = 0.4: v = -0.8 - 0.4 + 1.1 + 3 = 2.9, u = 1.45
    assert c.step([0.6], [0.2, 3.0])[0] == pytest.approx(1.45, rel=1e-12)
    assert c.perturbation[0] == pytest.approx(-1.1, rel=1e-12)
    assert Smcpe(0.1, np.zeros((1, 0)), 2.0, 1.0, 1.0, 2.0, -10.0, 10.0).N == 1


def test_third_order_coordinate():
    # s = e'' + 5 e' + 6 e  ((lambda + 2)(lambda + 3)); e = (0.5, 1, 2): s = 2 + 5 + 3 = 10
    # xi = 6 e' + 5 e'' = 16; v = -0.1 * 10 - 1 * 1 - 0 + 4 - 16 = -14; u = -7
    c = Smcpe(1e-3, [6.0, 5.0], 0.1, 1.0, 1.0, 2.0, -10.0, 10.0)
    assert c.N == 3
    assert c.step([1.0, 2.0, 3.0], [0.5, 1.0, 1.0, 4.0])[0] == pytest.approx(-7.0, rel=1e-14)
    assert c.s[0] == pytest.approx(10.0, rel=1e-14)


def test_broadcasting_and_coupled_input_matrix():
    B = [[2.0, 1.0], [0.0, 1.0]]  # B^-1 = [[0.5, -0.5], [0, 1]]
    c = Smcpe(0.1, [2.0], 1.0, 0.5, 1.0, B, -2.0, 2.0)
    full = Smcpe(0.1, [[2.0], [2.0]], [1.0, 1.0], [0.5, 0.5], [1.0, 1.0], B, [-2.0, -2.0], [2.0, 2.0])
    assert (c.M, c.N) == (2, 2)
    x = [[0.1, 0.2], [0.0, -0.3]]
    xd = [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]
    # s = (0.2 + 0.2, -0.3) = (0.4, -0.3), sat = s, xi = (0.4, -0.6)
    # v = -s - 0.5 s + xd'' - xi = (0, 1.05);  u = B^-1 v = (-0.525, 1.05)
    u = c.step(x, xd)
    np.testing.assert_allclose(u, [-0.525, 1.05], rtol=1e-14)
    np.testing.assert_array_equal(full.step(x, xd), u)
    # Psi_hat = ((0.3, -0.2) - (0.2, -0.3)) / 0.1 - B u = (1, 1) - (0, 1.05) = (1, -0.05)
    x2 = [[0.1, 0.3], [0.0, -0.2]]
    c.step(x2, xd)
    full.step(x2, xd)
    np.testing.assert_allclose(c.perturbation, [1.0, -0.05], rtol=1e-12)
    np.testing.assert_array_equal(full.perturbation, c.perturbation)


# -- faults --------------------------------------------------------------------------------------------------------
def test_fault_holds_output_and_commits_nothing():
    c = second_order()
    c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    u2 = c.step([0.31, -0.1], [0.0, 0.0, 1.0])
    s2, psi2 = c.s, c.perturbation
    for bad_x, bad_xd in (([math.nan, 0.0], [0.0, 0.0, 1.0]), ([0.3, 0.0], [0.0, math.inf, 1.0]),
                          ([0.3, 0.0], [0.0, 0.0, -math.inf])):
        held = c.step(bad_x, bad_xd)
        np.testing.assert_array_equal(held, u2)
        assert c.fault
        np.testing.assert_array_equal(c.s, s2)
        np.testing.assert_array_equal(c.perturbation, psi2)
    assert c.fault_count == 3
    # After the fault: no valid previous sample -> the last committed Psi_hat (10.3), not a backward difference.
    # e = (0.32, -0.05): s = 0.59, sat = 1, xi = -0.1; v = -1.77 - 0.5 - 10.3 + 1 + 0.1 = -11.47; u = -2.8675
    u = c.step([0.32, -0.05], [0.0, 0.0, 1.0])
    assert not c.fault and c.fault_count == 3
    assert c.perturbation[0] == pytest.approx(10.3, rel=1e-12)
    assert u[0] == pytest.approx(-2.8675, rel=1e-12)
    # The next one differences against the post-fault sample: (-0.04 + 0.05) / 0.01 - 4 * (-2.8675) = 12.47
    c.step([0.33, -0.04], [0.0, 0.0, 1.0])
    assert c.perturbation[0] == pytest.approx(12.47, rel=1e-12)
    c.reset()
    assert c.fault_count == 0 and not c.fault
    np.testing.assert_array_equal(c.u, [0.0])


def test_fault_on_the_first_step_keeps_the_zero_estimate():
    c = second_order()
    np.testing.assert_array_equal(c.step([math.nan, 0.0], [0.0, 0.0, 1.0]), [0.0])
    assert c.fault and c.fault_count == 1
    assert c.step([0.3, -0.2], [0.0, 0.0, 1.0])[0] == pytest.approx(-0.075, rel=1e-14)


def test_non_finite_result_is_a_fault():
    c = second_order()
    u1 = c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    # finite inputs whose error overflows: e = 1e308 - (-1e308) = inf
    held = c.step([1e308, 0.0], [-1e308, 0.0, 1.0])
    np.testing.assert_array_equal(held, u1)
    assert c.fault and c.fault_count == 1
    assert c.s[0] == pytest.approx(0.4)
    # the storable bound: dt = 0.01, ||B^-1|| = 0.25 -> Lx = largest power of two <= DBL_MAX / 800 = 2^1014
    lx = 2.0**1014
    assert c.storable_bound == lx
    c.reset()
    c.step([0.0, -lx], [0.0, 0.0, 0.0])
    assert not c.fault
    c.step([0.0, lx], [0.0, 0.0, 0.0])  # (2 Lx) / dt = 3.5e307: finite, so no fault
    assert not c.fault
    held = c.u
    np.testing.assert_array_equal(c.step([0.0, np.nextafter(lx, math.inf)], [0.0, 0.0, 0.0]), held)
    assert c.fault and c.fault_count == 1  # beyond Lx: not storable, whatever the rest of the law gives


# -- sliding-surface validation -------------------------------------------------------------------------------------
HURWITZ = [
    # (C_0 .. C_{N-2}, polynomial, strictly Hurwitz?)
    ([1.0], "lambda + 1", True),
    ([0.0], "lambda", False),
    ([-1.0], "lambda - 1", False),
    ([2.0, 3.0], "(lambda + 1)(lambda + 2)", True),
    ([3.0, 2.0], "lambda^2 + 2 lambda + 3", True),
    ([1.0, 0.0], "lambda^2 + 1 (roots +-i)", False),
    ([0.0, 1.0], "lambda (lambda + 1)", False),
    ([-1.0, 1.0], "lambda^2 + lambda - 1", False),
    ([1.0, -2.0], "(lambda - 1)^2", False),
    ([6.0, 11.0, 6.0], "(lambda + 1)(lambda + 2)(lambda + 3)", True),
    ([1.0, 1.0, 1.0], "(lambda + 1)(lambda^2 + 1)", False),
    ([2.0, 1.0, 2.0], "(lambda + 2)(lambda^2 + 1)", False),
    ([8.0, 2.0, 1.0], "lambda^3 + lambda^2 + 2 lambda + 8 (Routh: 2 - 8 < 0)", False),
    ([1.0, 3.0, 3.0], "(lambda + 1)^3", True),
    ([24.0, 50.0, 35.0, 10.0], "(lambda + 1)(lambda + 2)(lambda + 3)(lambda + 4)", True),
    ([4.0, 0.0, 5.0, 0.0], "(lambda^2 + 1)(lambda^2 + 4)", False),
    ([math.nan], "NaN", False),
    ([1.0, math.inf], "inf", False),
]


@pytest.mark.parametrize("coeffs,poly,ok", HURWITZ, ids=[h[1] for h in HURWITZ])
def test_hurwitz_table(coeffs, poly, ok):
    args = (1e-3, coeffs, 1.0, 1.0, 0.1, 1.0, -1.0, 1.0)
    if ok:
        assert Smcpe(*args).N == len(coeffs) + 1
    else:
        with pytest.raises(ValueError, match="^surface:"):
            Smcpe(*args)


def test_hurwitz_rejects_any_bad_row():
    with pytest.raises(ValueError, match="^surface:.*row 1"):
        Smcpe(1e-3, [[2.0], [-2.0]], 1.0, 1.0, 0.1, np.eye(2), -1.0, 1.0)


@given(re=st.lists(st.floats(0.05, 5.0), min_size=1, max_size=5), im=st.lists(st.floats(0.0, 5.0), max_size=2),
       unstable=st.booleans())
def test_hurwitz_agrees_with_roots(re, im, unstable):
    # roots -re_i (real) and -re_j +- i im_j (pairs); flip one real part to unstable
    roots = [complex(-r) for r in re]
    for r, w in zip(re, im):
        roots += [complex(-r, w), complex(-r, -w)]
    if unstable:
        roots[0] = -roots[0]
    poly = np.real(np.poly(roots))  # monic, highest power first
    coeffs = poly[1:][::-1]  # C_0 .. C_{N-2}
    ok = bool(np.all(np.roots(poly).real < 0))
    assert ok == (not unstable)
    args = (1e-3, coeffs, 1.0, 1.0, 0.1, 1.0, -1.0, 1.0)
    if ok:
        Smcpe(*args)
    else:
        with pytest.raises(ValueError, match="^surface:"):
            Smcpe(*args)


# -- parameter validation -------------------------------------------------------------------------------------------
GOOD = dict(dt=1e-3, surface=[2.0], P=1.0, k=0.5, eps=0.1, B=1.0, u_min=-1.0, u_max=1.0)
BAD = [
    ("dt", dict(dt=0.0)), ("dt", dict(dt=-1.0)), ("dt", dict(dt=math.nan)),
    ("surface", dict(surface=[[2.0], [2.0]])),  # two rows for M = 1
    ("surface", dict(surface=np.ones((1, 1, 1)))),
    ("surface", dict(surface=2.0)),  # a bare scalar is not (N-1,) or (M, N-1)
    ("P", dict(P=-1e-9)), ("P", dict(P=math.inf)), ("P", dict(P=[1.0, 2.0])),
    ("k", dict(k=-1.0)), ("k", dict(k=math.nan)),
    ("eps", dict(eps=0.0)), ("eps", dict(eps=-0.1)), ("eps", dict(eps=math.inf)),
    ("B", dict(B=0.0)), ("B", dict(B=math.nan)), ("B", dict(B=[1.0, 2.0])), ("B", dict(B=np.ones((2, 3)))),
    ("B", dict(B=[[1.0, 2.0], [2.0, 4.0]], surface=[2.0])),  # singular 2 x 2
    ("B", dict(B=[[1.0, 1.0], [1.0, 1.0 + 1e-16]])),  # singular to rounding
    ("u_min", dict(u_min=1.0)), ("u_min", dict(u_min=2.0)), ("u_min", dict(u_min=-math.inf)),
    ("u_max", dict(u_max=math.inf)), ("u_max", dict(u_max=[1.0, 2.0])),
]


@pytest.mark.parametrize("name,bad", BAD)
def test_validation_names_the_parameter(name, bad):
    kw = dict(GOOD)
    kw.update(bad)
    with pytest.raises(ValueError, match="^" + name + ":"):
        Smcpe(**kw)


@pytest.mark.parametrize("name", ["dt", "surface", "P", "k", "eps", "B", "u_min", "u_max"])
@pytest.mark.parametrize("junk", ["abc", None, 1j, True])
def test_non_numeric_is_a_type_error(name, junk):
    kw = dict(GOOD)
    kw[name] = junk
    with pytest.raises(TypeError, match="^" + name):
        Smcpe(**kw)


def test_near_singular_threshold_is_relative():
    # |det B| <= 16 eps max|B|^M is rejected whatever the scale of B
    for scale in (1e-150, 1.0, 1e150):
        Smcpe(1e-3, [2.0], 1.0, 1.0, 0.1, scale * np.array([[1.0, 0.5], [0.5, 1.0]]), -1.0, 1.0)
        with pytest.raises(ValueError, match="^B:"):
            Smcpe(1e-3, [2.0], 1.0, 1.0, 0.1, scale * np.array([[1.0, 1.0], [1.0, 1.0]]), -1.0, 1.0)
    Smcpe(1e-3, [2.0], 1.0, 1.0, 0.1, 1e-300, -1.0, 1.0)  # M = 1: only B = 0 is singular


def test_step_shapes():
    c = second_order()
    c.step(np.array([[0.0, 0.0]]), np.array([[0.0, 0.0, 0.0]]))  # (M, N) form for M = 1
    with pytest.raises(ValueError, match="^x:"):
        c.step([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="^xd:"):
        c.step([0.0, 0.0], [0.0, 0.0])
    with pytest.raises(TypeError, match="^x"):
        c.step("ab", [0.0, 0.0, 0.0])
    m2 = Smcpe(1e-3, [2.0], 1.0, 1.0, 0.1, np.eye(2), -1.0, 1.0)
    with pytest.raises(ValueError, match="^x:"):
        m2.step([0.0, 0.0], np.zeros((2, 3)))  # 1-D only for M = 1
    with pytest.raises(ValueError, match="^xd:"):
        m2.step(np.zeros((2, 2)), np.zeros((3, 3)))
    assert c.fault_count == 0 and m2.fault_count == 0  # shape errors are not faults


# -- API ------------------------------------------------------------------------------------------------------------
def test_run_equals_repeated_steps_and_carries_state():
    gen = np.random.default_rng(5)
    x = gen.normal(size=(50, 2, 3))
    xd = gen.normal(size=(50, 2, 4))
    x[17, 1, 0] = math.nan
    args = (1e-2, [[6.0, 5.0], [2.0, 3.0]], [1.0, 2.0], 0.3, [0.5, 0.05], [[1.0, 0.2], [-0.1, 2.0]], -3.0, 3.0)
    a, b = Smcpe(*args), Smcpe(*args)
    u = np.vstack([a.run(x[:20], xd[:20]), a.run(x[20:], xd[20:])])
    assert u.shape == (50, 2)
    np.testing.assert_array_equal(u, [b.step(xi, xdi) for xi, xdi in zip(x, xd)])
    assert a.fault_count == b.fault_count == 1
    np.testing.assert_array_equal(a.perturbation, b.perturbation)
    # M = 1 records may drop the axis dimension
    c1, c2 = second_order(), second_order()
    x1, xd1 = gen.normal(size=(30, 2)), gen.normal(size=(30, 3))
    np.testing.assert_array_equal(c1.run(x1, xd1), c2.run(x1[:, None, :], xd1[:, None, :]))
    assert c1.run(np.zeros((0, 2)), np.zeros((0, 3))).shape == (0, 1)
    with pytest.raises(ValueError, match="^XD:"):
        c1.run(np.zeros((3, 2)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="^X:"):
        c1.run(np.zeros((3, 3)), np.zeros((3, 3)))


def test_set_input_matrix_keeps_state():
    c = second_order()
    c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    c.set_input_matrix(2.0)
    np.testing.assert_allclose(c.u, [-0.075], rtol=1e-14)  # state kept
    # Psi_hat = 10 - 2 * (-0.075) = 10.15 with the new B; v = -1.56 - 0.5 - 10.15 + 1.2 = -11.01; u = v / 2
    u = c.step([0.31, -0.1], [0.0, 0.0, 1.0])
    assert c.perturbation[0] == pytest.approx(10.15, rel=1e-12)
    assert u[0] == pytest.approx(-5.505, rel=1e-12)
    for bad, exc in ((0.0, ValueError), (np.eye(2), ValueError), (math.inf, ValueError), ("x", TypeError)):
        with pytest.raises(exc, match="^B"):
            c.set_input_matrix(bad)
    c.step([0.31, -0.1], [0.0, 0.0, 1.0])
    assert c.perturbation[0] == pytest.approx(0.0 - 2.0 * -5.505, rel=1e-12)  # B = 2 still in force


def test_views_are_copies():
    c = second_order()
    u = c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    u[0] = 99.0
    c.u[0] = 99.0
    c.s[0] = 99.0
    assert c.u[0] == pytest.approx(-0.075) and c.s[0] == pytest.approx(0.4)
    x = np.array([0.31, -0.1])
    c.step(x, [0.0, 0.0, 1.0])
    x[1] = 1e6  # the stored previous sample is not the caller's array
    c.step([0.31, -0.1], [0.0, 0.0, 1.0])
    assert c.perturbation[0] == pytest.approx(0.0 - 4.0 * -2.79, rel=1e-12)


# -- the estimator-loop condition ---------------------------------------------------------------------------------
def closed_loop(b_true: float, b_nominal: float, steps: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """x'' = b_true u + 0.5 sin(t) (ZOH, exact discretisation), tracking x_d = 1 from rest."""
    dt = 1e-3
    c = Smcpe(dt, [10.0], 10.0, 1.0, 0.05, b_nominal, -50.0, 50.0)
    pos = vel = 0.0
    us, es = [], []
    for i in range(steps):
        u = c.step([pos, vel], [1.0, 0.0, 0.0])[0]
        acc = b_true * u + 0.5 * math.sin(i * dt)
        pos, vel = pos + vel * dt + 0.5 * acc * dt * dt, vel + acc * dt
        us.append(u)
        es.append(pos - 1.0)
    return np.array(us), np.array(es)


def test_estimator_loop_stable_inside_0_2_and_not_outside():
    # eigenvalue of B_true B^-1: 0.5 and 1.8 inside (0, 2), 2.5 outside
    for ratio in (0.5, 1.0, 1.8):
        u, e = closed_loop(ratio, 1.0)
        assert abs(e[-1]) < 1e-3, ratio
        assert np.max(np.abs(np.diff(u[-500:]))) < 0.5, ratio  # no chatter
    u, e = closed_loop(2.5, 1.0)
    assert np.max(np.abs(np.diff(u[-500:]))) > 10.0  # the estimator loop oscillates sample to sample


# -- the contract every controller keeps: the rest value clamped into the limits, the law in increment form, -----------
# -- the storable bound on inputs, configurations checked field by field -----------------------------------------------
def test_rest_value_is_clamped_into_the_limits():
    # reset() holds u = clip(0, u_min, u_max); a fault before the first good step returns it
    c = second_order(u_min=0.5, u_max=2.0)
    np.testing.assert_array_equal(c.u, [0.5])
    np.testing.assert_array_equal(c.step([math.nan, 0.0], [0.0, 0.0, 1.0]), [0.5])
    assert c.fault
    d = second_order(u_min=-3.0, u_max=-1.0)
    np.testing.assert_array_equal(d.u, [-1.0])
    d.step([0.3, -0.2], [0.0, 0.0, 1.0])
    d.reset()
    np.testing.assert_array_equal(d.u, [-1.0])


def test_increment_form_reuses_the_estimator_pair_after_a_fault():
    # u(t) = clip(u(t - dt) + B^-1 [w - xhat]); after a fault: clip(u_e + B^-1 [w - xhat_e])
    c = second_order(u_min=-1.0, u_max=1.0)
    c.step([0.3, -0.2], [0.0, 0.0, 1.0])  # u = -0.075
    c.step([0.31, -0.1], [0.0, 0.0, 1.0])  # clipped to -1; xhat_e = 10, u_e = -0.075
    c.step([math.inf, 0.0], [0.0, 0.0, 1.0])  # fault: nothing committed
    # e = (0, 0): w = x_d'' = 10.3 -> u_e + (10.3 - 10) / 4 = -0.075 + 0.075 = 0
    assert c.step([0.0, 0.0], [0.0, 0.0, 10.3])[0] == pytest.approx(0.0, abs=1e-12)
    assert c.perturbation[0] == pytest.approx(10.3, rel=1e-12)


def test_fault_count_saturates():
    c = second_order()
    c._fault_count = 2**32 - 2
    c.step([math.nan, 0.0], [0.0, 0.0, 0.0])
    c.step([math.nan, 0.0], [0.0, 0.0, 0.0])
    assert c.fault_count == 2**32 - 1


@pytest.mark.parametrize("name,bad", [
    ("dt", dict(dt=5e-324)),  # 1/dt overflows
    ("dt", dict(dt=math.inf)),
    ("eps", dict(eps=5e-324)),  # 1/eps overflows
    ("B", dict(B=5e-324)),  # B^-1 = inv(B/scale)/scale overflows
    ("B", dict(B=-0.0)),
    ("B", dict(B=[[1e-300, 0.0], [0.0, 5e-324]], surface=[2.0])),  # B/scale singular
])
def test_derived_quantities_must_be_finite(name, bad):
    kw = dict(GOOD)
    kw.update(bad)
    with pytest.raises(ValueError, match="^" + name + ":"):
        Smcpe(**kw)


def test_huge_but_invertible_input_matrix_is_accepted():
    # the singularity test is made on B/scale, so a huge or tiny well-conditioned B is fine
    for scale in (1e300, 1e-300):
        c = Smcpe(1e-3, [2.0], 1.0, 1.0, 0.1, scale * np.array([[1.0, 0.5], [0.5, 1.0]]), -1.0, 1.0)
        assert c.M == 2 and np.all(np.isfinite(c.config["B"]))


def test_checks_are_made_in_the_contract_order():
    order = ["dt", "surface", "P", "k", "eps", "B", "u_min"]
    bad = dict(dt=0.0, surface=[-1.0], P=-1.0, k=-1.0, eps=0.0, B=0.0, u_min=2.0)
    for i, name in enumerate(order):
        kw = dict(GOOD)
        kw.update({n: bad[n] for n in order[i:]})
        with pytest.raises(ValueError, match="^" + name + ":") as exc:
            Smcpe(**kw)
        assert exc.value.field == name
    kw = dict(GOOD, u_max=math.nan)
    with pytest.raises(ValueError, match="^u_max:"):
        Smcpe(**kw)
    kw = dict(GOOD, u_min=math.nan, u_max=math.nan)
    with pytest.raises(ValueError, match="^u_min:"):
        Smcpe(**kw)


@pytest.mark.parametrize("name,bad,status", [
    ("dt", 5e-324, "NotFinite"), ("dt", 0.0, "OutOfRange"), ("surface", [-1.0], "NotHurwitz"),
    ("surface", [math.nan], "NotFinite"), ("P", -1.0, "OutOfRange"), ("eps", 5e-324, "NotFinite"),
    ("B", 0.0, "Singular"), ("B", 5e-324, "NotFinite"), ("u_min", 1.0, "NotOrdered"), ("u_max", math.inf, "NotFinite"),
])
def test_rejections_carry_the_status(name, bad, status):
    with pytest.raises(ValueError) as exc:
        Smcpe(**dict(GOOD, **{name: bad}))
    assert (exc.value.field, exc.value.status) == (name, status)


def test_config_is_a_copy_of_the_fields_in_force():
    c = Smcpe(**GOOD)
    cfg = c.config
    assert list(cfg) == ["dt", "surface", "P", "k", "eps", "B", "u_min", "u_max"]
    assert cfg["dt"] == 1e-3
    np.testing.assert_array_equal(cfg["surface"], [[2.0]])
    np.testing.assert_array_equal(cfg["B"], [[1.0]])
    cfg["P"][0] = 99.0
    assert c.config["P"][0] == 1.0
    c.set_input_matrix(2.0)
    np.testing.assert_array_equal(c.config["B"], [[2.0]])
    assert c.storable_bound == 2.0**1011  # largest power of two <= DBL_MAX / (8 * 1000)


def test_perturbation_keeps_the_input_matrix_it_was_formed_with():
    c = second_order()
    c.step([0.3, -0.2], [0.0, 0.0, 1.0])
    c.step([0.31, -0.1], [0.0, 0.0, 1.0])
    before = c.perturbation  # 10 - 4 * (-0.075) = 10.3
    c.set_input_matrix(2.0)
    np.testing.assert_array_equal(c.perturbation, before)
