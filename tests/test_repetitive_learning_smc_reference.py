"""The numpy reference of sliding-mode repetitive learning control against closed forms (eq. 36, 40-46)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _testing as testing
from flexctl._contract import ConfigError
from flexctl.reference import RepetitiveLearningSmc
from flexctl.reference.repetitive_learning_smc import input_bound

# Small: P = 200 steps, alpha = 5 -> L = 40 grid points, N = 8 hats (5 grid points per hat), span 0.1 s.
SMALL = dict(dt=1e-3, period=0.2, n_shapes=8, alpha=5, kernel_slope=20.0, Lambda=[3.0, 5.0], Gamma=[2.0, 1.0],
             Q=[0.5, 0.25], K=[10.0, 20.0], K_L=[40.0, 80.0], delta=0.05, u_min=[-50.0, -60.0],
             u_max=[50.0, 70.0])


def make(**over):
    return RepetitiveLearningSmc(**dict(SMALL, **over))


def periodic_distance(a: float, b: float, period: float) -> float:
    d = abs(a - b) % period
    return min(d, period - d)


# -- kernel (eq. 40-42) --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("i", [0, 1, 7, 55, 100, 199])
def test_kernel_is_the_periodic_triangle(i):
    c = make()
    t = i * c.dt
    taus = np.arange(c.grid_size) * c.alpha * c.dt
    expect = [max(0.0, 1.0 - c.kernel_slope * periodic_distance(t, tau, c.period)) for tau in taus]
    np.testing.assert_allclose(c.kernel_weights(i), expect, rtol=0, atol=1e-12)


@pytest.mark.parametrize("i", [0, 5, 100, 195])
def test_trapezoid_of_the_kernel_is_its_area_on_the_grid(i):
    # kinks on grid nodes (span 0.1 s = 20 grid steps): the trapezoid is exact, area 1/m
    c = make()
    h = c.alpha * c.dt
    assert h * c.kernel_weights(i).sum() == pytest.approx(1.0 / c.kernel_slope, rel=1e-12)
    assert c.kernel_weights(i).max() == 1.0  # K(t, t) = 1 when t is a grid point


# -- hats (eq. 44) -------------------------------------------------------------------------------------------------
def test_hats_interpolate_the_coefficients_on_the_grid():
    c = make()
    gen = testing.rng(1)
    coeff = gen.normal(size=(2, 8))
    c._c = coeff.copy()
    got = c.influence_on_grid()
    x = np.arange(40) * 5 * 8 / 200.0  # tau N / T
    for j in range(40):
        n0 = int(math.floor(x[j]))
        f = x[j] - n0
        np.testing.assert_allclose(got[:, j], (1 - f) * coeff[:, n0] + f * coeff[:, (n0 + 1) % 8], atol=1e-15)
    # on the nodes (every 5th grid point) the interpolation is the coefficient itself
    np.testing.assert_array_equal(got[:, ::5], coeff)


def test_hats_are_a_partition_of_unity():
    c = make()
    c._c = np.full((2, 8), 2.5)
    np.testing.assert_allclose(c.influence_on_grid(), 2.5, rtol=1e-15)


# -- trapezoid of a known I_hat (eq. 43) ---------------------------------------------------------------------------
def test_feedforward_of_a_constant_influence_is_its_value_over_m():
    c = make()
    c._c = np.array([np.full(8, 3.0), np.full(8, -1.5)])
    for i in (0, 5, 40):  # learning-grid instants: the kernel's kinks are on the grid, trapezoid exact
        np.testing.assert_allclose(c._feedforward(i), [3.0 / 20.0, -1.5 / 20.0], rtol=1e-12)


def test_feedforward_is_the_trapezoid_sum_by_hand():
    c = make()
    gen = testing.rng(2)
    coeff = gen.normal(size=(2, 8))
    c._c = coeff.copy()
    h = 5e-3
    for i in (0, 3, 77, 199):
        t = i * 1e-3
        total = np.zeros(2)
        for j in range(40):
            tau = j * h
            kern = max(0.0, 1.0 - 20.0 * periodic_distance(t, tau, 0.2))
            x = tau * 8 / 0.2
            n0 = int(math.floor(x + 1e-12))
            f = x - n0
            total += h * kern * ((1 - f) * coeff[:, n0 % 8] + f * coeff[:, (n0 + 1) % 8])
        np.testing.assert_allclose(c._feedforward(i), total, rtol=1e-12, atol=1e-14)


def test_feedforward_of_a_sinusoid_is_attenuated_by_the_triangle_transform():
    # int max(0, 1 - m|u|) cos(w u) du = (1/m) sinc^2(w / (2m)): the kernel transform low-passes I_hat
    c = RepetitiveLearningSmc(dt=1e-3, period=2.0, n_shapes=400, alpha=1, kernel_slope=4.0, Lambda=1.0,
                              Gamma=0.0, Q=0.0, K=1.0, K_L=1.0, delta=1.0, u_min=-10.0, u_max=10.0)
    w = 2 * math.pi / 2.0
    c._c = np.sin(w * np.arange(400) * 2.0 / 400).reshape(1, -1)
    x = w / (2 * 4.0)
    gain = (1 / 4.0) * (math.sin(x) / x) ** 2
    for i in (0, 333, 1000, 1777):
        assert c._feedforward(i)[0] == pytest.approx(gain * math.sin(w * i * 1e-3), abs=2e-5)


# -- one step, by hand (eq. 46, 36, 45) ----------------------------------------------------------------------------
def test_first_two_steps_by_hand():
    c = make()
    e, ed = np.array([0.01, -0.02]), np.array([0.3, 0.1])
    d = SMALL["delta"]
    lam, gam, q, k, kl = (np.array(SMALL[n], dtype=float) for n in ("Lambda", "Gamma", "Q", "K", "K_L"))
    u = c.step(e, ed)
    z = e * 1e-3
    s = ed + lam * e + gam * z
    np.testing.assert_allclose(c.s, s, rtol=1e-15)
    np.testing.assert_allclose(u, -q * s / (np.abs(s) + d) - k * s, rtol=1e-14)  # w_hat = 0 before learning
    np.testing.assert_array_equal(c.feedforward, 0.0)
    # i = 0 is a learning step: x = 0, f = 0, only C[0] moves, by K_L s alpha dt
    expect = np.zeros((2, 8))
    expect[:, 0] = -kl * s * 5e-3
    np.testing.assert_allclose(c.coefficients, expect, rtol=1e-15)
    c0 = expect[:, 0]
    # step i = 1: not a learning step; w_hat from the hat of node 0 alone (grid points j < 5 and j > 35)
    e2, ed2 = np.array([-0.004, 0.002]), np.array([0.05, -0.2])
    u2 = c.step(e2, ed2)
    w = np.zeros(2)
    for j in range(40):
        kern = max(0.0, 1.0 - 20.0 * periodic_distance(1e-3, j * 5e-3, 0.2))
        x = j / 5.0
        phi0 = 1 - x if x < 1 else (x - 7 if x > 7 else 0.0)
        w += 5e-3 * kern * phi0 * c0
    z2 = z + e2 * 1e-3
    s2 = ed2 + lam * e2 + gam * z2
    np.testing.assert_allclose(c.feedforward, w, rtol=1e-12)
    np.testing.assert_allclose(u2, w - q * s2 / (np.abs(s2) + d) - k * s2, rtol=1e-12)
    np.testing.assert_allclose(c.coefficients, expect, rtol=0)  # unchanged


def test_learning_step_splits_between_the_two_active_hats():
    c = make()
    for _ in range(15):  # to phase 15 (a learning step: 15 % 5 == 0), x = 15 * 8 / 200 = 0.6
        c.step([0.0, 0.0], [0.0, 0.0])
    before = c.coefficients
    c.step([0.0, 0.0], [1.0, 2.0])
    s = c.s
    delta = c.coefficients - before
    kl = np.array(SMALL["K_L"])
    np.testing.assert_allclose(delta[:, 0], -kl * 0.4 * s * 5e-3, rtol=1e-13)
    np.testing.assert_allclose(delta[:, 1], -kl * 0.6 * s * 5e-3, rtol=1e-13)
    assert np.all(delta[:, 2:] == 0)


def test_the_last_hat_wraps_to_the_first():
    c = make()
    for _ in range(195):  # phase 195: x = 7.8, hats 7 and 0
        c.step([0.0, 0.0], [0.0, 0.0])
    c.step([0.0, 0.0], [1.0, 1.0])
    d = c.coefficients
    kl = np.array(SMALL["K_L"])
    np.testing.assert_allclose(d[:, 7], -kl * 0.2 * c.s * 5e-3, rtol=1e-12)
    np.testing.assert_allclose(d[:, 0], -kl * 0.8 * c.s * 5e-3, rtol=1e-12)


def test_output_is_clamped_to_the_limits():
    c = make()
    u = c.step([10.0, -10.0], [0.0, 0.0])
    np.testing.assert_array_equal(u, [-50.0, 70.0])


def test_integral_limit_bounds_the_sum():
    c = make(integral_limit=[1e-4, 1.0])
    for _ in range(50):
        c.step([0.01, 0.01], [0.0, 0.0])
    np.testing.assert_allclose(c.integral, [1e-4, 0.5e-3], rtol=1e-12)


# -- phase bookkeeping ---------------------------------------------------------------------------------------------
def test_phase_and_learning_instants_over_periods():
    c = make()
    gen = testing.rng(3)
    for k in range(3 * 200 + 17):
        assert c.phase == k % 200 and c.k == k
        before = c.coefficients
        c.step(gen.normal(size=2) * 1e-2, gen.normal(size=2) * 1e-1)
        changed = np.flatnonzero(np.any(c.coefficients != before, axis=0))
        i = k % 200
        if i % 5:
            assert changed.size == 0
        else:
            x = i * 8 / 200
            n0 = math.floor(x)
            allowed = {n0 % 8} if x == n0 else {n0 % 8, (n0 + 1) % 8}
            assert set(changed.tolist()) <= allowed and len(changed) >= 1
    assert c.phase == 17


def test_faults_hold_the_output_and_keep_the_phase():
    c = make()
    for _ in range(12):
        c.step([1e-3, 2e-3], [1e-2, 0.0])
    u, s, C, z, w = c.u, c.s, c.coefficients, c.integral, c.feedforward
    for bad in ([math.nan, 0.0], [0.0, math.inf], [-math.inf, math.nan]):
        k = c.k
        y = c.step(bad, [0.0, 0.0])
        np.testing.assert_array_equal(y, u)
        assert c.fault and c.k == k + 1
        np.testing.assert_array_equal(c.coefficients, C)
        np.testing.assert_array_equal(c.integral, z)
        np.testing.assert_array_equal(c.s, s)
        np.testing.assert_array_equal(c.feedforward, w)
    assert c.fault_count == 3 and c.phase == 15
    # the learning step at phase 15 was skipped, the next good one (phase 15 again only a period later) writes there
    c.step([0.0, 0.0], [0.0, 0.0])
    assert not c.fault and c.fault_count == 3 and c.phase == 16


def test_a_value_beyond_the_storable_bound_faults_and_a_moderate_one_does_not():
    c = make()
    bound = input_bound(np.array(SMALL["Lambda"]), np.array(SMALL["Gamma"]), np.array(SMALL["Q"]),
                        np.array(SMALL["K"]), np.array(SMALL["K_L"]), 5, 0.2)
    # X is a power of two with 2 S X <= DBL_MAX < 4 S X
    s = (1 + np.array(SMALL["Lambda"]) + SMALL["Gamma"]) * (1 + np.array(SMALL["Q"]) + SMALL["K"]
                                                              + np.array(SMALL["K_L"]) * 5) + 0.2 + 1
    assert np.all(np.log2(bound) == np.round(np.log2(bound)))
    with np.errstate(over="ignore"):
        assert np.all(2 * s * bound <= np.finfo(float).max) and np.all(4 * s * bound > np.finfo(float).max)
    c.step([0.0, bound[1] * 2], [0.0, 0.0])
    assert c.fault
    y = c.step([bound[0], -bound[1]], [bound[0], bound[1]])  # at the bound: accepted, everything finite
    assert not c.fault and np.all(np.isfinite(y)) and np.all(np.isfinite(c.coefficients))
    for _ in range(300):
        y = c.step([1e-3, 1e-3], [0.0, 0.0])
        assert not c.fault and np.all(np.isfinite(y))


def test_reset_keeps_the_learning_on_request():
    c = make()
    gen = testing.rng(4)
    for _ in range(250):
        c.step(gen.normal(size=2) * 1e-2, gen.normal(size=2) * 1e-2)
    c.step([math.nan, 0.0], [0.0, 0.0])
    C = c.coefficients
    assert np.any(C != 0)
    c.reset(keep_learning=True)
    np.testing.assert_array_equal(c.coefficients, C)
    assert c.k == 0 and c.phase == 0 and not c.fault and c.fault_count == 0
    np.testing.assert_array_equal(c.s, 0.0)
    np.testing.assert_array_equal(c.integral, 0.0)
    np.testing.assert_array_equal(c.u, 0.0)
    # with the old learning kept, the first output is the feedforward at t = 0 minus the feedback
    y = c.step([0.0, 0.0], [0.0, 0.0])
    fresh = make()
    fresh._c = C.copy()
    np.testing.assert_allclose(y, fresh._feedforward(0), rtol=1e-13)
    c.reset()
    np.testing.assert_array_equal(c.coefficients, 0.0)


def test_rest_output_is_inside_the_limits():
    c = make(u_min=[1.0, -3.0], u_max=[2.0, -1.0])
    np.testing.assert_array_equal(c.u, [1.0, -1.0])


# -- the sign of eq. 45 ----------------------------------------------------------------------------------------------
def unit_mass_run(sign: float, periods: int):
    """x'' = u + d(t) with a periodic d under the controller (e = x, q_d = 0); the learning's sign flipped by
    hand when sign < 0 (the configuration only admits K_L >= 0). Returns per-period rms error and the rms
    distance of the learned feedforward from -d."""
    dt, period = 1e-3, 0.5
    c = RepetitiveLearningSmc(dt=dt, period=period, n_shapes=25, alpha=2, kernel_slope=20.0, Lambda=20.0,
                              Gamma=0.0, Q=0.0, K=20.0, K_L=12000.0, delta=1.0, u_min=-100.0, u_max=100.0)
    c._K_L = sign * c._K_L
    steps = 500
    t = np.arange(steps) * dt
    dist = 3.0 + 2.0 * np.sin(2 * np.pi * t / period)
    x = v = 0.0
    rms, ff_err = [], []
    for p in range(periods):
        es, ws = [], []
        for i in range(steps):
            u = c.step(x, v)[0]
            ws.append(c.feedforward[0])
            v += dt * (u + dist[i])
            x += dt * v
            es.append(x)
        rms.append(float(np.sqrt(np.mean(np.square(es)))))
        ff_err.append(float(np.sqrt(np.mean((np.array(ws) + dist) ** 2))))
    return rms, ff_err


def test_learning_cancels_a_periodic_disturbance_on_a_unit_mass():
    """With e = q - q_d and the minus sign of eq. 45 the learned feedforward converges to the input that cancels
    the disturbance, and the error falls period by period."""
    rms, ff_err = unit_mass_run(1.0, 12)
    assert rms[4] < 0.2 * rms[0]
    assert all(b < a for a, b in zip(ff_err[:6], ff_err[1:7]))
    assert ff_err[-1] < 0.35 * ff_err[0]


def test_the_flipped_sign_makes_the_error_grow():
    """The consequence of the sign choice: with C += K_L Phi s alpha dt the error doubles every period."""
    rms, _ = unit_mass_run(-1.0, 5)
    assert all(b > 1.5 * a for a, b in zip(rms, rms[1:]))


# -- configuration -------------------------------------------------------------------------------------------------
BAD = [
    ("dt", dict(dt=0.0), "OutOfRange"),
    ("dt", dict(dt=-1e-3), "OutOfRange"),
    ("dt", dict(dt=math.nan), "NotFinite"),
    ("dt", dict(dt=math.inf), "NotFinite"),
    ("period", dict(period=math.nan), "NotFinite"),
    ("period", dict(period=0.0), "OutOfRange"),
    ("period", dict(period=0.2005), "OutOfRange"),  # 200.5 steps
    ("period", dict(dt=5e-324), "OutOfRange"),  # period / dt overflows
    ("period", dict(dt=1e-20, period=1.0), "OutOfRange"),  # > 2^53 steps
    ("n_shapes", dict(n_shapes=1), "OutOfRange"),
    ("n_shapes", dict(n_shapes=513), "TooLong"),
    ("alpha", dict(alpha=0), "OutOfRange"),
    ("alpha", dict(alpha=3), "OutOfRange"),  # 200 % 3 != 0
    ("alpha", dict(alpha=1, period=9.0), "TooLong"),  # 9000 grid points > 8192
    ("kernel_slope", dict(kernel_slope=math.inf), "NotFinite"),
    ("kernel_slope", dict(kernel_slope=0.0), "OutOfRange"),
    ("kernel_slope", dict(kernel_slope=9.0), "OutOfRange"),  # span 0.222 s > T
    ("Lambda", dict(Lambda=[1.0, -1.0]), "OutOfRange"),
    ("Gamma", dict(Gamma=math.nan), "NotFinite"),
    ("Q", dict(Q=-0.1), "OutOfRange"),
    ("K", dict(K=[1.0, math.inf]), "NotFinite"),
    ("K_L", dict(K_L=-1.0), "OutOfRange"),
    ("delta", dict(delta=0.0), "OutOfRange"),
    ("delta", dict(delta=math.inf), "NotFinite"),
    ("u_min", dict(u_min=math.nan), "NotFinite"),
    ("u_max", dict(u_max=[1.0, math.inf]), "NotFinite"),
    ("u_min", dict(u_min=[50.0, 0.0]), "NotOrdered"),
    ("integral_limit", dict(integral_limit=math.nan), "NotFinite"),
    ("integral_limit", dict(integral_limit=math.inf), "NotFinite"),  # no bound is the default, the largest float
    ("integral_limit", dict(integral_limit=[1.0, 0.0]), "OutOfRange"),
]


@pytest.mark.parametrize("field, over, status", BAD, ids=[f"{f}-{i}" for i, (f, _, _) in enumerate(BAD)])
def test_bad_configuration_names_its_field(field, over, status):
    with pytest.raises(ConfigError) as info:
        make(**over)
    assert str(info.value).startswith(field + ":")
    assert info.value.field == field and info.value.status == status


@pytest.mark.parametrize("field, over", [
    ("Lambda", dict(K=[1.0, 2.0, 3.0])),  # Axes = 3 (the longest): Lambda, the first of length 2
    ("K", dict(Lambda=3.0, Gamma=2.0, Q=0.5, K=[1.0, 2.0], K_L=[1.0, 2.0, 3.0], u_min=-1.0, u_max=1.0)),
    ("u_min", dict(u_min=[1.0, 2.0, 3.0, 4.0])),  # more than 3 axes
    ("Lambda", dict(Lambda=[[1.0, 2.0]])),
])
def test_mismatched_lengths_name_the_field(field, over):
    with pytest.raises(ValueError, match=f"^{field}:"):
        make(**over)


@pytest.mark.parametrize("field, over", [("n_shapes", dict(n_shapes=8.0)), ("alpha", dict(alpha=True)),
                                         ("K", dict(K="1"))])
def test_wrong_types_name_the_field(field, over):
    with pytest.raises(TypeError, match=f"^{field}:"):
        make(**over)


def test_scalars_broadcast_and_one_axis_takes_scalars():
    c = RepetitiveLearningSmc(1e-3, 0.2, 8, 5, 20.0, 3.0, 2.0, 0.5, 10.0, 40.0, 0.05, -5.0, 5.0)
    assert c.axes == 1 and c.coefficients.shape == (1, 8)
    assert c.step(0.01, 0.0).shape == (1,)
    assert c.run(np.zeros(5), np.zeros(5)).shape == (5, 1)


def test_run_is_step_by_step():
    gen = testing.rng(5)
    e, ed = gen.normal(size=(450, 2)) * 1e-2, gen.normal(size=(450, 2)) * 1e-1
    e[100, 1] = math.nan
    a, b = make(), make()
    ys = a.run(e, ed)
    np.testing.assert_array_equal(ys, np.array([b.step(e[i], ed[i]) for i in range(450)]))
    assert a.fault_count == b.fault_count == 1


# -- properties ----------------------------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), i=st.integers(0, 199))
def test_feedforward_is_linear_in_the_coefficients(seed, i):
    gen = testing.rng(seed)
    a, b = gen.normal(size=(2, 8)), gen.normal(size=(2, 8))
    c = make()
    c._c = a
    wa = c._feedforward(i)
    c._c = b
    wb = c._feedforward(i)
    c._c = 2.0 * a - 3.0 * b
    np.testing.assert_allclose(c._feedforward(i), 2.0 * wa - 3.0 * wb, rtol=1e-12, atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(1e-6, 1e3))
def test_outputs_finite_and_inside_the_limits(seed, scale):
    gen = testing.rng(seed)
    c = make()
    e = scale * gen.normal(size=(220, 2))
    y = c.run(e, scale * gen.normal(size=(220, 2)))
    assert np.all(np.isfinite(y))
    assert np.all(y >= np.array(SMALL["u_min"])) and np.all(y <= np.array(SMALL["u_max"]))
    assert c.k == 220 and c.phase == 20


def test_seek_moves_the_phase_only():
    gen = testing.rng(6)
    e, ed = gen.normal(size=(300, 2)) * 1e-2, gen.normal(size=(300, 2)) * 1e-1
    a, b = make(), make()
    a.run(e[:100], ed[:100])
    b.run(e[:100], ed[:100])
    a.run(np.full((40, 2), np.nan), ed[100:140])  # 40 faulted steps: the phase moves on, nothing is learned
    b.seek(140)
    assert a.phase == b.phase == 140
    np.testing.assert_array_equal(a.run(e[140:], ed[140:]), b.run(e[140:], ed[140:]))
    np.testing.assert_array_equal(a.coefficients, b.coefficients)
    np.testing.assert_array_equal(a.input_bound, input_bound(np.array(SMALL["Lambda"]), np.array(SMALL["Gamma"]),
                                                             np.array(SMALL["Q"]), np.array(SMALL["K"]),
                                                             np.array(SMALL["K_L"]), 5, 0.2))
    with pytest.raises(ValueError, match="^k:"):
        a.seek(-1)
