"""flexctl._core.RepetitiveLearningSmc through Python: argument errors naming the field, fault bursts that keep
the phase, huge values, use before ``__init__``, reset(keep_learning), and core == reference on random shapes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from contract import INF, MAX, NAN, SHAPE, VALUE, Row, example_values
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _core, reference
from flexctl import _testing as testing

R = _core.RepetitiveLearningSmc
GOOD = dict(dt=1e-3, period=0.5, n_shapes=10, alpha=5, kernel_slope=20.0, Lambda=[30.0, 20.0, 10.0], Gamma=30.0,
            Q=1.0, K=[100.0, 350.0, 380.0], K_L=[150.0, 850.0, 950.0], delta=0.01, u_min=-50.0, u_max=50.0)
P = 500


def make(**over):
    return R(**dict(GOOD, **over))


def inputs(seed, t, axes=3):
    gen = testing.rng(seed)
    return 0.01 * gen.normal(size=(t, axes)), 0.1 * gen.normal(size=(t, axes))


# -- argument errors ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fld,value,exc", [
    ("n_shapes", 2.5, TypeError), ("n_shapes", True, TypeError), ("alpha", "5", TypeError), ("alpha", 5.0, TypeError),
    ("Lambda", "a", TypeError), ("Gamma", None, TypeError), ("Q", 1j, TypeError), ("dt", [1e-3], TypeError),
    ("K", np.ones((3, 1)), ValueError), ("K_L", np.ones(4), ValueError), ("delta", np.ones(0), ValueError),
    ("u_max", [50.0, 50.0], ValueError),  # 2 entries while Axes = 3
    ("period", 0.5003, ValueError), ("alpha", 7, ValueError),
])
def test_bad_arguments_name_their_field(fld, value, exc):
    with pytest.raises(exc, match=rf"^{fld}:"):
        make(**{fld: value})
    if exc is TypeError or fld in ("K", "K_L", "delta"):  # refused already by the Config setter
        cfg = R.Config(**GOOD)
        with pytest.raises(exc, match=rf"^{fld}:"):
            setattr(cfg, fld, value)


def test_step_and_run_shapes_name_their_argument():
    c = make()
    for bad in (0.0, np.zeros(2), np.zeros((3, 1))):
        with pytest.raises(ValueError, match=r"^e:"):
            c.step(bad, np.zeros(3))
        with pytest.raises(ValueError, match=r"^e_dot:"):
            c.step(np.zeros(3), bad)
    with pytest.raises(TypeError, match=r"^e:"):
        c.step("x", np.zeros(3))
    with pytest.raises(ValueError, match=r"^E:"):
        c.run(np.zeros((4, 2)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"^EDOT:"):
        c.run(np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(TypeError, match=r"^keep_learning:"):
        c.reset(1)
    assert c.k == 0 and c.fault_count == 0  # nothing stepped
    one = make(Lambda=1.0, K=1.0, K_L=1.0)
    assert one.axes == 1 and one.step(0.1, 0.2).shape == (1,)
    assert one.run(np.zeros(7), np.zeros(7)).shape == (7, 1)


def test_configure_changes_axes_and_keeps_the_old_config_on_failure():
    c = make()
    cfg = R.Config(**dict(GOOD, Lambda=2.0, K=[1.0, 2.0], K_L=0.0))
    assert cfg.axes == 2 and R.validate(cfg)
    c.configure(cfg)
    assert c.axes == 2 and c.coefficients.shape == (2, 10)
    bad = R.Config(**dict(GOOD, alpha=3))
    with pytest.raises(ValueError, match=r"^alpha:"):
        c.configure(bad)
    assert c.axes == 2 and list(c.config.K) == [1.0, 2.0]
    assert repr(c.config).startswith("RepetitiveLearningSmc.Config(dt=0.001, period=0.5, n_shapes=10, alpha=5")


def test_use_before_init_raises():
    obj = R.__new__(R)
    for name in ("coefficients", "feedforward", "s", "u", "k", "phase", "fault", "fault_count", "config", "axes"):
        with pytest.raises(TypeError, match="__init__"):
            getattr(obj, name)
    with pytest.raises(TypeError, match="__init__"):
        obj.step(np.zeros(3), np.zeros(3))
    with pytest.raises(TypeError, match="__init__"):
        obj.run(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(TypeError, match="__init__"):
        obj.reset()


# -- faults ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e308])
def test_a_burst_holds_u_learns_nothing_and_keeps_the_phase(bad):
    E, EDOT = inputs(1, 3 * P)
    start, length = 740, 123  # across learning steps
    E2 = E.copy()
    E2[start:start + length, 1] = bad
    a = make()
    U = a.run(E2, EDOT)
    assert np.all(np.isfinite(U))
    np.testing.assert_array_equal(U[start:start + length], np.broadcast_to(U[start - 1], (length, 3)))
    assert a.fault_count == length and a.k == 3 * P and a.phase == (3 * P) % P
    # the same as a controller that saw the good steps only, skipping the burst with seek()
    b = make()
    b.run(E[:start], EDOT[:start])
    c_before = b.coefficients
    b.seek(start + length)
    Ub = b.run(E[start + length:], EDOT[start + length:])
    np.testing.assert_array_equal(U[start + length:], Ub)
    np.testing.assert_array_equal(a.coefficients, b.coefficients)
    assert not np.array_equal(c_before, b.coefficients)


def test_input_bound_is_accepted_and_twice_it_faults():
    c = make()
    x = c.input_bound
    assert np.all(x >= 1e150) and np.all(x == 2.0 ** np.floor(np.log2(x)))  # powers of two
    for sign in (1.0, -1.0):
        for _ in range(20):
            u = c.step(sign * x, -sign * x)
            assert not c.fault and np.all(np.isfinite(u)) and np.all(np.abs(u) <= 50.0)
    assert np.all(np.isfinite(c.coefficients)) and np.all(np.abs(c.coefficients) <= x[:, None])
    assert np.all(np.isfinite(c.s)) and np.all(np.isfinite(c.feedforward))
    held = c.u
    np.testing.assert_array_equal(c.step(2.0 * x, np.zeros(3)), held)
    assert c.fault
    c.step(np.full(3, 1e-3), np.zeros(3))
    assert not c.fault


def test_huge_values_match_the_reference():
    """Inputs at and beyond the storable bound: the same fault decisions and the same saturated state."""
    E, EDOT = inputs(2, 2 * P)
    core = make()
    x = core.input_bound
    gen = testing.rng(3)
    for i in gen.integers(0, 2 * P, 60):
        E[i] = x * gen.choice([-1.0, 1.0, 0.5, 2.0, 1e-100], size=3)
    ref = reference.RepetitiveLearningSmc(**GOOD)
    U = core.run(E, EDOT)
    Ur = np.array([ref.step(E[i], EDOT[i]) for i in range(2 * P)])
    assert core.fault_count == ref.fault_count
    assert np.max(np.abs(U - Ur)) <= 1e-12 * np.max(np.abs(U))
    np.testing.assert_allclose(core.coefficients, ref.coefficients, rtol=1e-12, atol=0)


# -- keep_learning ----------------------------------------------------------------------------------------------
def test_reset_keep_learning():
    E, EDOT = inputs(4, 3 * P)
    c = make()
    c.run(E, EDOT)
    learned = c.coefficients
    assert np.any(learned != 0.0)
    c.reset(keep_learning=True)
    assert c.k == 0 and c.phase == 0 and not c.fault and np.all(c.s == 0.0)
    np.testing.assert_array_equal(c.coefficients, learned)
    c.step(np.zeros(3), np.zeros(3))  # s = 0: the feedforward of the kept coefficients alone
    ref = reference.RepetitiveLearningSmc(**GOOD)
    ref.run(E, EDOT) if hasattr(ref, "run") else [ref.step(E[i], EDOT[i]) for i in range(3 * P)]
    ref.reset(keep_learning=True)
    ref.step(np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(c.feedforward, ref.feedforward, rtol=1e-12, atol=1e-300)
    assert np.all(c.feedforward != 0.0)
    c.reset()
    assert np.all(c.coefficients == 0.0)
    c.step(np.zeros(3), np.zeros(3))
    assert np.all(c.feedforward == 0.0)


# -- core == reference -------------------------------------------------------------------------------------------
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), axes=st.integers(1, 3), n_shapes=st.integers(2, 30),
       alpha=st.sampled_from([1, 2, 4, 5, 8]), grid=st.integers(8, 60), span=st.floats(0.05, 1.0),
       p_bad=st.sampled_from([0.0, 0.01]))
def test_core_equals_reference_on_random_shapes(seed, axes, n_shapes, alpha, grid, span, p_bad):
    gen = testing.rng(seed)
    dt = float(gen.choice([1e-3, 2e-3, 0.01]))
    p = alpha * grid
    period = p * dt
    slope = 2.0 / (span * period)  # span as a fraction of the period
    vec = lambda lo, hi: gen.uniform(lo, hi, axes)  # noqa: E731
    kw = dict(dt=dt, period=period, n_shapes=n_shapes, alpha=alpha, kernel_slope=slope, Lambda=vec(0, 30),
              Gamma=vec(0, 30), Q=vec(0, 2), K=vec(0, 400), K_L=vec(0, 1000), delta=vec(0.001, 0.1),
              u_min=-vec(1, 50), u_max=vec(1, 50), integral_limit=vec(0.01, 1.0))
    core = R(**kw)
    ref = reference.RepetitiveLearningSmc(**kw)
    assert core.period_steps == p and core.grid_points == grid
    t = 3 * p
    E, EDOT = 0.01 * gen.normal(size=(t, axes)), 0.1 * gen.normal(size=(t, axes))
    bad = gen.random(t) < p_bad
    E[bad, 0] = np.nan
    U = core.run(E, EDOT)
    Ur = np.array([ref.step(E[i], EDOT[i]) for i in range(t)]).reshape(t, axes)
    scale = max(1.0, float(np.max(np.abs(U))))
    assert np.max(np.abs(U - Ur)) <= 1e-12 * scale
    assert core.fault_count == ref.fault_count == int(bad.sum())
    assert core.k == ref.k == t and core.phase == ref.phase == 0
    cscale = max(1e-300, float(np.max(np.abs(ref.coefficients))))
    assert np.max(np.abs(core.coefficients - np.asarray(ref.coefficients).reshape(axes, n_shapes))) <= 1e-12 * cscale
    np.testing.assert_allclose(core.s, np.ravel(ref.s), rtol=1e-9, atol=1e-12 * scale)
    np.testing.assert_allclose(core.feedforward, np.ravel(ref.feedforward), rtol=1e-9, atol=1e-12 * scale)


def test_config_before_init_and_defaults():
    cfg = R.Config.__new__(R.Config)
    for call in (lambda: cfg.dt, lambda: cfg.Lambda, lambda: repr(cfg), lambda: R.validate(cfg),
                 lambda: make().configure(cfg), lambda: setattr(cfg, "alpha", 5)):
        with pytest.raises(TypeError, match="__init__"):
            call()
    d = R.Config()
    res = R.validate(d)
    assert not res and res.field == "dt" and res.status == _core.Status.OutOfRange
    assert (d.n_shapes, d.alpha, d.kernel_slope, d.delta, d.u_min, d.u_max) == (2, 1, 1.0, 1.0, -1.0, 1.0)
    assert d.integral_limit == MAX  # no anti-windup bound: the largest finite value (an infinity is NotFinite)
    assert R(**GOOD).config.integral_limit.tolist() == [MAX] * 3  # the keyword default is the same
    d.dt, d.period, d.kernel_slope = 1e-3, 1.0, 2.0
    assert R.validate(d)
    c = R.__new__(R)
    c.__init__(**GOOD)  # the explicit __init__ path (tp_init) works too
    assert c.axes == 3 and c.period_steps == P


# -- on the R-theta-Z robot ---------------------------------------------------------------------------------------
def _robot_run(k_l_factor: float, periods: int = 8):
    """A periodic joint reference (T = 2 s) on RThetaZRobot, the seed's K and Lambda, Gamma = 0 (so that the learning
    alone takes the constant part, gravity on Z included), K_L = factor * K: per period, the RMS of w_hat - w_d
    relative to RMS(w_d), with w_d = M(q_d) q_d'' + h(q_d, q_d') the reference's inverse-dynamics input, and the
    RMS tracking error."""
    from flexctl.papers.plants import RThetaZRobot

    T, dt = 2.0, 1e-3
    p = int(round(T / dt))
    w = 2.0 * math.pi / T
    t = np.arange(p)[:, None] * dt
    amp, off, ph = np.array([0.3, 0.05, 0.05]), np.array([0.0, 0.25, 0.0]), np.array([0.0, 1.0, 2.0])
    q_d, qd_d, qdd_d = off + amp * np.sin(w * t + ph), amp * w * np.cos(w * t + ph), -amp * w * w * np.sin(w * t + ph)
    plant = RThetaZRobot(dt=dt)
    w_d = plant.inverse_dynamics(q_d, qd_d, qdd_d)
    K = np.array([100.0, 350.0, 380.0])
    c = R(dt=dt, period=T, n_shapes=40, alpha=5, kernel_slope=8.0, Lambda=30.0, Gamma=0.0, Q=1.0, K=K,
          K_L=k_l_factor * K, delta=0.01, u_min=-200.0, u_max=200.0)
    x = [*q_d[0], *qd_d[0]]
    ff_err, track = [], []
    for _ in range(periods):
        W, E = np.empty((p, 3)), np.empty((p, 3))
        for i in range(p):
            e = np.array(x[:3]) - q_d[i]
            u = c.step(e, np.array(x[3:]) - qd_d[i])
            W[i], E[i] = c.feedforward, e
            x = plant.step_floats(x, u)
        ff_err.append(np.sqrt(np.mean((W - w_d) ** 2, axis=0) / np.mean(w_d ** 2, axis=0)))
        track.append(np.sqrt(np.mean(E ** 2, axis=0)))
    return np.array(ff_err), np.array(track), c.fault_count


def test_learned_feedforward_approaches_the_inverse_dynamics_on_the_robot():
    # DC learning factor per period K_L (T/N) / (m K) = 60 * 0.05 / 8 = 0.375
    ff, track, faults = _robot_run(60.0)
    plain_ff, plain_track, _ = _robot_run(0.0, periods=2)
    assert faults == 0
    assert np.all(np.diff(ff, axis=0) < 0.0), ff  # closer to w_d every period, on every axis
    assert np.all(ff[-1] < 0.25) and np.all(ff[0] > 0.8), ff
    assert np.all(np.diff(track, axis=0) < 0.0), track
    assert np.all(track[-1] < 0.3 * plain_track[-1]), (track[-1], plain_track[-1])
    np.testing.assert_allclose(plain_ff, 1.0)  # no learning: w_hat = 0


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
# A short period (P = 1000 steps: 3000 steps are 3 periods), 20 hats, a 40-point support, three different axes.
RLSMC_GOOD = dict(dt=1e-3, period=1.0, n_shapes=20, alpha=5, kernel_slope=10.0, Lambda=[30.0, 20.0, 10.0],
                  Gamma=[30.0, 5.0, 0.0], Q=[1.0, 0.5, 2.0], K=[100.0, 350.0, 380.0], K_L=[150.0, 850.0, 950.0],
                  delta=[0.01, 0.05, 0.1], u_min=[-50.0, -40.0, -30.0], u_max=[50.0, 60.0, 30.0],
                  integral_limit=[MAX, 0.05, 1.0])


def rlsmc_inputs(gen, t):
    return 0.01 * gen.normal(size=(t, 3)), 0.1 * gen.normal(size=(t, 3))


def rlsmc_poison(gen, inp, i, v):
    inp[int(gen.integers(0, 2))][i, int(gen.integers(0, 3))] = v


RLSMC_INVALID = (
    ("dt", dict(dt=0.0), VALUE, "both"),
    ("dt", dict(dt=-1e-3), VALUE, "both"),
    ("dt", dict(dt=NAN), VALUE, "both"),
    ("dt", dict(dt=INF), VALUE, "both"),
    ("period", dict(period=NAN), VALUE, "both"),
    ("period", dict(period=INF), VALUE, "both"),
    ("period", dict(period=0.0), VALUE, "both"),
    ("period", dict(period=1.0005), VALUE, "both"),  # 1000.5 steps
    ("period", dict(dt=5e-324), VALUE, "both"),  # T / dt overflows
    ("n_shapes", dict(n_shapes=1), VALUE, "both"),
    ("n_shapes", dict(n_shapes=-3), VALUE, "both"),
    ("n_shapes", dict(n_shapes=513), VALUE, "both"),  # > MaxShapes
    ("alpha", dict(alpha=0), VALUE, "both"),
    ("alpha", dict(alpha=3), VALUE, "both"),  # 1000 % 3 != 0
    ("alpha", dict(alpha=1, period=10.0), VALUE, "both"),  # L = 10000 > MaxGrid
    ("kernel_slope", dict(kernel_slope=0.0), VALUE, "both"),
    ("kernel_slope", dict(kernel_slope=NAN), VALUE, "both"),
    ("kernel_slope", dict(kernel_slope=1.5), VALUE, "both"),  # span 2/m > T
    ("Lambda", dict(Lambda=-1.0), VALUE, "both"),
    ("Lambda", dict(Lambda=[1.0, 2.0]), SHAPE, "both"),  # 2 entries, Axes = 3
    ("Gamma", dict(Gamma=[1.0, NAN, 1.0]), VALUE, "both"),
    ("Q", dict(Q=-0.5), VALUE, "both"),
    ("K", dict(K=INF), VALUE, "both"),
    ("K_L", dict(K_L=[1.0, -1.0, 1.0]), VALUE, "both"),
    ("delta", dict(delta=0.0), VALUE, "both"),
    ("delta", dict(delta=NAN), VALUE, "both"),
    ("u_min", dict(u_min=[50.0, -40.0, -30.0]), VALUE, "both"),  # u_min == u_max
    ("u_min", dict(u_min=NAN), VALUE, "both"),
    ("u_max", dict(u_max=INF), VALUE, "both"),
    ("integral_limit", dict(integral_limit=0.0), VALUE, "both"),
    ("integral_limit", dict(integral_limit=NAN), VALUE, "both"),
    ("integral_limit", dict(integral_limit=INF), VALUE, "both"),
    ("K", dict(K=np.ones(4)), SHAPE, "core"),  # Axes = 4 > 3
)

RLSMC = Row(
    id="repetitive_learning_smc_3x20",
    core=_core.RepetitiveLearningSmc,
    reference=reference.RepetitiveLearningSmc,
    good=RLSMC_GOOD,
    invalid=RLSMC_INVALID,
    limits=lambda cfg: (np.asarray(cfg["u_min"]), np.asarray(cfg["u_max"])),
    inputs=rlsmc_inputs,
    args=lambda inp, i: (inp[0][i], inp[1][i]),
    batch=lambda inp: (inp[0], inp[1]),
    poison=rlsmc_poison,
    method_args={"step": (np.zeros(3), np.zeros(3)), "run": (np.zeros((2, 3)), np.zeros((2, 3))),
                 "reset": (False,), "seek": (5,)},
)


ROWS = (RLSMC,)


def test_example_shows_what_it_says():
    """examples/05_repetitive_learning_smc.py (mirrored by its C++ twin, tests/test_examples.py): the periodic error learned down to a tenth."""
    v = example_values("repetitive_learning_smc")
    assert v["max_error"][-1] < 0.1 * v["max_error"][0]
