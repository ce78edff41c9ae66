"""flexctl._core.Smcpe (C++) against flexctl.reference.Smcpe (written from Jalili & Olgac 1998, eq. 8-15).

Invalid configurations, fault semantics and determinism are contract tests (test_contract.py)."""

from __future__ import annotations

import numpy as np
import pytest
from contract import INF, NAN, SHAPE, VALUE, Row, example_values, rel_err
from hypothesis import given
from hypothesis import strategies as st

from flexctl import _core, reference
from flexctl import _testing as testing

IMPLS = [_core.Smcpe, reference.Smcpe]
SHAPES = [(1, 1), (1, 2), (1, 3), (1, 4), (2, 2), (2, 3), (3, 2), (3, 4)]


def random_config(gen: np.random.Generator, m: int, n: int) -> dict:
    """Hurwitz surfaces from random negative real roots; B near identity; limits that saturate."""
    rows = [np.atleast_1d(np.poly(-gen.uniform(0.5, 5.0, n - 1)))[::-1][:-1] for _ in range(m)]
    surface = np.array(rows, dtype=float).reshape(m, n - 1)
    return dict(dt=float(gen.choice([1e-3, 5e-4, 2e-3])), surface=surface, P=gen.uniform(0.0, 5.0, m),
                k=gen.uniform(0.0, 2.0, m), eps=gen.uniform(0.01, 0.5, m),
                B=np.eye(m) + 0.3 * gen.normal(size=(m, m)), u_min=-gen.uniform(0.5, 3.0, m),
                u_max=gen.uniform(0.5, 3.0, m))


def random_inputs(gen: np.random.Generator, t: int, m: int, n: int, faults: bool):
    """Smooth-ish measured/desired derivative streams (random walks), with NaN/Inf sprinkled in."""
    X = np.cumsum(0.002 * gen.normal(size=(t, m, n)), axis=0) + 0.01 * gen.normal(size=(t, m, n))
    XD = np.cumsum(0.002 * gen.normal(size=(t, m, n + 1)), axis=0)
    if faults:
        for arr in (X, XD):
            idx = gen.random(arr.shape) < 2e-4
            arr[idx] = gen.choice([np.nan, np.inf, -np.inf], size=int(idx.sum()))
    return X, XD



@pytest.mark.slow  # 8 shapes x 1e4 steps (the contract and the short hypothesis runs keep core == reference fast)
@pytest.mark.parametrize("m,n", SHAPES)
def test_cpp_equals_reference_long_random_run(m, n):
    gen = testing.rng(1000 * m + n)
    cfg = random_config(gen, m, n)
    X, XD = random_inputs(gen, 10_000, m, n, faults=True)
    cpp, ref = _core.Smcpe(**cfg), reference.Smcpe(**cfg)
    ucpp = cpp.run(X, XD)
    uref = ref.run(X, XD)
    assert rel_err(ucpp, uref) <= 1e-12
    assert np.all(np.isfinite(ucpp))
    assert np.all((ucpp >= cfg["u_min"] - 1e-15) & (ucpp <= cfg["u_max"] + 1e-15))
    assert cpp.fault_count == ref.fault_count > 0
    # saturation and the boundary layer were both exercised
    at_limit = np.isclose(ucpp, cfg["u_min"]) | np.isclose(ucpp, cfg["u_max"])
    assert 0 < at_limit.mean() < 1
    # step-by-step, with the exposed state compared every step
    cpp.reset()
    ref.reset()
    inside = 0
    for t in range(2000):
        x, xd = (X[t, 0], XD[t, 0]) if m == 1 and t % 2 else (X[t], XD[t])
        assert rel_err(cpp.step(x, xd), ref.step(x, xd)) <= 1e-12
        assert cpp.fault == ref.fault
        assert rel_err(cpp.s, ref.s) <= 1e-12
        assert rel_err(cpp.perturbation, ref.perturbation) <= 1e-11
        inside += int(np.any(np.abs(ref.s) < cfg["eps"]))
    assert inside > 0


@given(seed=st.integers(0, 2**31), shape=st.sampled_from(SHAPES), scale=st.sampled_from([1e-3, 1.0, 1e3]))
def test_cpp_equals_reference_hypothesis(seed, shape, scale):
    m, n = shape
    gen = testing.rng(seed)
    cfg = random_config(gen, m, n)
    X, XD = random_inputs(gen, 300, m, n, faults=seed % 3 == 0)
    u1 = _core.Smcpe(**cfg).run(scale * X, scale * XD)
    u2 = reference.Smcpe(**cfg).run(scale * X, scale * XD)
    assert rel_err(u1, u2) <= 1e-12


def test_first_step_is_full_law_with_zero_estimate():
    for impl in IMPLS:
        c = impl(1e-3, [2.0], 3.0, 0.5, 0.1, 4.0, -100.0, 100.0)
        x, xd = np.array([0.1, 0.2]), np.array([0.0, 0.0, 1.0])
        # s = 0.2 + 2*0.1 = 0.4, xi = 2*0.2 = 0.4; u = (-3*0.4 - 0.5*1 + 1 - 0.4)/4
        assert c.step(x, xd)[0] == pytest.approx((-1.2 - 0.5 + 1.0 - 0.4) / 4.0, rel=1e-14)
        assert c.perturbation[0] == 0.0


def test_fault_flag_and_resume_match():
    cfg = dict(dt=1e-3, surface=[[1.0, 2.0], [3.0, 3.0]], P=1.0, k=0.2, eps=0.05, B=[[1.0, 0.2], [0.0, 2.0]],
               u_min=-5.0, u_max=5.0)
    outs = []
    for impl in IMPLS:
        c = impl(**cfg)
        x = np.full((2, 3), 0.01)
        xd = np.zeros((2, 4))
        c.step(x, xd)
        held = c.step(x * 1.1, xd).copy()
        bad = x.copy()
        bad[1, 2] = np.nan
        np.testing.assert_array_equal(c.step(bad, xd), held)
        assert c.fault and c.fault_count == 1
        r = c.step(x, xd)
        assert not c.fault and np.all(np.isfinite(r))
        outs.append(r)
    np.testing.assert_allclose(outs[0], outs[1], rtol=1e-13)


def test_set_input_matrix_state_dependent():
    outs = []
    for impl in IMPLS:
        c = impl(1e-3, [1.0], 1.0, 0.1, 0.1, 1.0, -10.0, 10.0)
        c.step([0.1, 0.0], [0.0, 0.0, 0.0])
        c.step([0.1, 0.002], [0.0, 0.0, 0.0])
        before = c.perturbation.copy()
        u_prev = c.u.copy()
        c.set_input_matrix(2.0)
        np.testing.assert_array_equal(c.perturbation, before)  # the estimate was formed with the old B
        # next step: u = u_prev + B_new^-1 (w - xhat); w and xhat by hand
        x, xd = np.array([0.1, 0.003]), np.zeros(3)
        s = 0.003 + 1.0 * 0.1
        w = -1.0 * s - 0.1 * min(1.0, s / 0.1) + 0.0 - 1.0 * 0.003
        xhat = (0.003 - 0.002) / 1e-3
        u = c.step(x, xd)
        assert u[0] == pytest.approx(u_prev[0] + (w - xhat) / 2.0, rel=1e-12)
        assert c.perturbation[0] == pytest.approx(xhat - 2.0 * u_prev[0], rel=1e-12)
        outs.append(u)
        with pytest.raises(ValueError, match="^B"):
            c.set_input_matrix(0.0)
    np.testing.assert_allclose(outs[0], outs[1], rtol=1e-13)


GOOD = dict(dt=1e-3, surface=[1.0, 3.0, 3.0], P=1.0, k=0.5, eps=0.1, B=1.0, u_min=-1.0, u_max=1.0)


@pytest.mark.parametrize("impl", IMPLS, ids=["core", "reference"])
def test_bad_shapes(impl):
    c = impl(**GOOD)
    with pytest.raises(ValueError, match="^x"):
        c.step(np.zeros(3), np.zeros(5))
    with pytest.raises(ValueError, match="^xd"):
        c.step(np.zeros(4), np.zeros(4))
    with pytest.raises(ValueError, match="^X"):
        c.run(np.zeros((10, 3)), np.zeros((10, 5)))


def test_overflow_of_finite_inputs_is_the_same_fault_in_both():
    """Near the largest double the law overflows: both implementations treat it as a fault (hold)."""
    for impl in IMPLS:
        c = impl(1e-3, [], 3.0, 0.0, 1.0, 1.0, -1.0, 1.0)
        assert c.step([1e308], [0.0, 0.0])[0] == 0.0 and c.fault  # -P s = -3e308 overflows
        # resumes like a first step (no previous sample, Psi_hat = 0): u = -P s = -0.3
        assert c.step([0.1], [0.0, 0.0])[0] == pytest.approx(-0.3, rel=1e-14) and not c.fault


@pytest.mark.slow  # 100 hypothesis examples near the float range (the contract's huge values of smcpe_1x1 stay fast)
@given(seed=st.integers(0, 2**31), n=st.sampled_from([1, 2, 4]))
def test_cpp_equals_reference_at_the_edge_of_the_float_range(seed, n):
    gen = testing.rng(seed)
    cfg = random_config(gen, 1, n)
    X, XD = random_inputs(gen, 400, 1, n, faults=True)
    huge = gen.random(X.shape) < 0.05
    X[huge] = gen.choice([-1.0, 1.0], int(huge.sum())) * 10.0 ** gen.uniform(300, 308, int(huge.sum()))
    cpp, ref = _core.Smcpe(**cfg), reference.Smcpe(**cfg)
    u1, u2 = cpp.run(X, XD), ref.run(X, XD)
    assert rel_err(u1, u2) <= 1e-12
    assert cpp.fault_count == ref.fault_count
    assert np.all(np.isfinite(u1))


@pytest.mark.parametrize("bad", [np.array([1 + 1j]), np.array([True]), np.array(["1"]), np.array([None], dtype=object)])
def test_non_real_arrays_are_type_errors(bad):
    for impl in IMPLS:
        with pytest.raises(TypeError):
            impl(**dict(GOOD, B=bad))
        with pytest.raises(TypeError):
            impl(**GOOD).step(np.zeros(4).astype(bad.dtype) if bad.dtype.kind != "O" else bad, np.zeros(5))
    with pytest.raises(TypeError, match="^dt"):
        _core.Smcpe(**dict(GOOD, dt=True))


def test_length_one_array_is_not_broadcast_to_several_axes():
    cfg = dict(dt=1e-3, surface=[1.0], P=[1.0], k=0.5, eps=0.1, B=np.eye(2), u_min=-1.0, u_max=1.0)
    for impl in IMPLS:
        with pytest.raises(ValueError, match="^P"):
            impl(**cfg)
        assert impl(**dict(cfg, P=1.0)).M == 2


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
def smcpe_good(m: int, n: int) -> dict:
    gen = testing.rng(100 * m + n)
    rows = [np.atleast_1d(np.poly(-gen.uniform(0.5, 5.0, n - 1)))[::-1][:-1] for _ in range(m)]
    return dict(dt=1e-3, surface=np.array(rows, dtype=float).reshape(m, n - 1), P=gen.uniform(0.5, 5.0, m),
                k=gen.uniform(0.1, 2.0, m), eps=gen.uniform(0.01, 0.5, m), B=np.eye(m) + 0.2 * gen.normal(size=(m, m)),
                u_min=-gen.uniform(0.5, 3.0, m), u_max=gen.uniform(0.5, 3.0, m))


def smcpe_inputs(m: int, n: int):
    def gen_inputs(gen, t):
        X = np.cumsum(0.002 * gen.normal(size=(t, m, n)), axis=0) + 0.01 * gen.normal(size=(t, m, n))
        XD = np.cumsum(0.002 * gen.normal(size=(t, m, n + 1)), axis=0)
        return X, XD
    return gen_inputs


def smcpe_poison(gen, inp, i, v):
    arr = inp[0] if gen.random() < 0.5 else inp[1]
    arr[i, int(gen.integers(0, arr.shape[1])), int(gen.integers(0, arr.shape[2]))] = v


def smcpe_invalid(m: int, n: int) -> tuple:
    g = smcpe_good(m, n)
    row = np.array(g["surface"][0]) if n > 1 else np.zeros(0)
    cases = [
        ("dt", dict(dt=0.0), VALUE, "both"),
        ("dt", dict(dt=-1e-3), VALUE, "both"),
        ("dt", dict(dt=NAN), VALUE, "both"),
        ("dt", dict(dt=INF), VALUE, "both"),
        ("dt", dict(dt=5e-324), VALUE, "both"),  # 1/dt overflows
        ("P", dict(P=-1.0), VALUE, "both"),
        ("P", dict(P=INF), VALUE, "both"),
        ("P", dict(P=NAN), VALUE, "both"),
        ("P", dict(P=np.ones(m + 1)), SHAPE, "both"),
        ("k", dict(k=-0.1), VALUE, "both"),
        ("k", dict(k=NAN), VALUE, "both"),
        ("eps", dict(eps=0.0), VALUE, "both"),
        ("eps", dict(eps=-1.0), VALUE, "both"),
        ("eps", dict(eps=INF), VALUE, "both"),
        ("eps", dict(eps=NAN), VALUE, "both"),
        ("eps", dict(eps=5e-324), VALUE, "both"),  # 1/eps overflows
        ("B", dict(B=np.zeros((m, m))), VALUE, "both"),
        ("B", dict(B=np.full((m, m), NAN)), VALUE, "both"),
        ("B", dict(B=np.full((m, m), INF)), VALUE, "both"),
        ("B", dict(B=np.full((m, m), 1e-320) + np.eye(m) * 1e-320), VALUE, "both"),  # B^-1 overflows
        ("u_min", dict(u_min=g["u_max"]), VALUE, "both"),  # u_min == u_max
        ("u_min", dict(u_min=g["u_max"] + 1.0), VALUE, "both"),
        ("u_min", dict(u_min=-INF), VALUE, "both"),
        ("u_max", dict(u_max=NAN), VALUE, "both"),
        ("u_max", dict(u_max=INF), VALUE, "both"),
        ("surface", dict(surface=np.zeros((m + 1, max(n - 1, 1)))), SHAPE, "both"),
    ]
    if m >= 2:
        b = np.ones((m, m))  # rank one
        cases.append(("B", dict(B=b), VALUE, "both"))
        b = np.eye(m)
        b[1] = b[0] * (1.0 + 1e-15)
        b[1, 1] = 1e-16
        cases.append(("B", dict(B=b), VALUE, "both"))  # ill-conditioned
    if n >= 2:
        for bad in (-1.0, 0.0, NAN, INF):
            r = row.copy()
            r[0] = bad
            cases.append(("surface", dict(surface=np.tile(r, (m, 1))), VALUE, "both"))
    if n == 4:
        cases.append(("surface", dict(surface=[10.0, 1.0, 1.0]), VALUE, "both"))  # positive but not Hurwitz
        cases.append(("surface", dict(surface=[1.0, 4.0, 6.0, 4.0]), SHAPE, "core"))  # N = 5 > 4
    if m == 1:
        cases.append(("B", dict(B=np.eye(4)), SHAPE, "core"))  # M = 4 > 3
    return tuple(cases)


def smcpe_row(m: int, n: int) -> Row:
    good = smcpe_good(m, n)
    return Row(
        id=f"smcpe_{m}x{n}",
        core=_core.Smcpe,
        reference=reference.Smcpe,
        good=good,
        invalid=smcpe_invalid(m, n),
        limits=lambda cfg: (np.asarray(cfg["u_min"]), np.asarray(cfg["u_max"])),
        inputs=smcpe_inputs(m, n),
        args=lambda inp, i: (inp[0][i], inp[1][i]),
        batch=lambda inp: (inp[0], inp[1]),
        poison=smcpe_poison,
        method_args={"step": (np.zeros((m, n)), np.zeros((m, n + 1))),
                     "run": (np.zeros((2, m, n)), np.zeros((2, m, n + 1))),
                     "step_into": (np.zeros(m), np.zeros((m, n)), np.zeros((m, n + 1))),
                     "set_input_matrix": (np.eye(m),),
                     "run_linear_plant": (np.eye(2), np.ones((2, m)), np.ones((m * n, 2)), np.zeros((2, m, n + 1)))},
    )


ROWS = (smcpe_row(1, 1), smcpe_row(1, 4), smcpe_row(2, 3), smcpe_row(3, 2))


def test_example_shows_what_it_says():
    """examples/02_smcpe.py (mirrored by its C++ twin, tests/test_examples.py): a 25 % mass error tracked to 1e-4 within the actuator's 3 N."""
    v = example_values("smcpe")
    assert abs(v["final_error"][0]) < 1e-4
    assert v["peak_u"][0] <= 3.0
