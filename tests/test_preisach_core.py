"""flexctl._core.Preisach and Cnia through Python: argument errors name their parameter, faults hold, the
binding is safe before ``__init__`` and keeps the model alive, the inversion meets its tolerance, and the core
agrees with the numpy reference (flexctl.reference) on long random histories."""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest
from contract import everett_table
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _core, reference
from flexctl import _testing as testing

TABLE = everett_table(testing.rng(811), 20, span=3.0)
GOOD = dict(everett=TABLE, u_min=-0.5, u_max=1.5)


def model(**over):
    return _core.Preisach(**dict(GOOD, **over))


# -- argument errors ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("over,exc,name", [
    (dict(everett=np.zeros((4, 5))), ValueError, "everett"),
    (dict(everett=np.zeros((2, 3, 3))), ValueError, "everett"),
    (dict(everett=np.zeros(4)), ValueError, "everett"),
    (dict(everett=np.zeros((129, 129))), ValueError, "everett"),
    (dict(everett="table"), TypeError, "everett"),
    (dict(everett=TABLE.astype(complex)), TypeError, "everett"),
    (dict(everett=None), TypeError, "everett"),
    (dict(u_min="0"), TypeError, "u_min"),
    (dict(u_min=[0.0, 1.0]), TypeError, "u_min"),
    (dict(u_max=None), TypeError, "u_max"),
    (dict(u_max=math.inf), ValueError, "u_max"),
    (dict(u_min=2.0), ValueError, "u_max"),
    (dict(max_memory=1), ValueError, "max_memory"),
    (dict(max_memory=-3), ValueError, "max_memory"),
    (dict(max_memory=2.5), TypeError, "max_memory"),
    (dict(max_memory=10**40), ValueError, "max_memory"),
])
def test_preisach_argument_errors_name_the_parameter(over, exc, name):
    with pytest.raises(exc, match=rf"^{name}:"):
        model(**over)


def test_preisach_value_errors_carry_status_and_rule():
    bad = TABLE.copy()
    bad[9, 2] -= 0.5  # a negative cell mass: not a valid (monotone) Everett table
    res = _core.Preisach.validate(_core.Preisach.Config(bad, -0.5, 1.5))
    assert not res and res.field == "everett" and res.status == _core.Status.OutOfRange
    with pytest.raises(ValueError, match=r"^everett: out of range \("):
        model(everett=bad)
    with pytest.raises(ValueError, match=r"^everett: exceeds the compile-time capacity"):
        model(everett=np.zeros((200, 200)))
    assert _core.Preisach.validate(_core.Preisach.Config(TABLE, 0.0, 0.0)).status == _core.Status.NotOrdered


@pytest.mark.parametrize("kw,exc,name", [
    (dict(eps=-1.0), ValueError, "eps"),
    (dict(eps=0.0), ValueError, "eps"),
    (dict(eps=math.nan), ValueError, "eps"),
    (dict(eps="1"), TypeError, "eps"),
    (dict(eps=1e-3, rel_eps=1e-3), ValueError, "eps"),
    (dict(rel_eps=-0.1), ValueError, "rel_eps"),
    (dict(rel_eps=math.inf), ValueError, "rel_eps"),
    (dict(rel_eps=0.0), ValueError, "eps"),
    (dict(max_iterations=0), ValueError, "max_iterations"),
    (dict(max_iterations=201), ValueError, "max_iterations"),
    (dict(max_iterations=3.0), TypeError, "max_iterations"),
    (dict(max_iterations=-1), ValueError, "max_iterations"),
])
def test_cnia_argument_errors_name_the_parameter(kw, exc, name):
    with pytest.raises(exc, match=rf"^{name}:"):
        _core.Cnia(model(), **kw)


def test_cnia_model_must_be_an_initialised_core_preisach():
    with pytest.raises(TypeError, match=r"^model:"):
        _core.Cnia(reference.Preisach(**GOOD))
    with pytest.raises(TypeError, match=r"^model:.*__init__"):
        _core.Cnia(_core.Preisach.__new__(_core.Preisach))
    with pytest.raises(TypeError, match=r"^model:"):
        _core.Cnia(None)


def test_run_shapes_and_types():
    p = model()
    for bad in (np.zeros((2, 2)), np.float64(1.0)):
        with pytest.raises(ValueError, match=r"^u:"):
            p.run(bad)
    with pytest.raises(TypeError, match=r"^u:"):
        p.run(["a", "b"])
    with pytest.raises(TypeError, match=r"^u:"):
        p.apply(None)
    c = _core.Cnia(p)
    with pytest.raises(ValueError, match=r"^f_d:"):
        c.run(np.zeros((3, 1)))
    with pytest.raises(TypeError, match=r"^f_d:"):
        c.step("1")
    assert p.run([0.1, 1, np.float32(0.2)]).dtype == np.float64
    assert p.run(np.zeros(0)).shape == (0,)


# -- state, faults, huge values ------------------------------------------------------------------------------------
def test_new_model_is_negative_saturation_and_properties():
    p = model()
    assert p.output == -p.span and p.input == -0.5 and p.memory.size == 0 and p.merges == 0
    assert p.span == TABLE[-1, 0]
    assert p.apply(1.5) == pytest.approx(p.span, abs=1e-14)
    y = p.apply(0.2)
    assert p.memory.tolist() == [1.5] and p.output == y and p.input == 0.2
    assert p.trial(0.9) == p.apply(0.9)
    p.reset(0.7)
    assert p.memory.size == 0 and p.input == 0.7
    p.reset()
    assert p.output == -p.span
    cfg = p.config
    np.testing.assert_array_equal(cfg.everett, TABLE)
    assert (cfg.u_min, cfg.u_max, cfg.max_memory) == (-0.5, 1.5, 64)
    assert "Preisach.Config(everett=" in repr(cfg)


def test_nan_inf_bursts_and_huge_values():
    gen = testing.rng(5)
    u = 0.5 + 0.9 * np.sin(np.cumsum(gen.normal(0, 0.2, 5000)))
    bad = gen.random(5000) < 0.05
    bad[100:140] = True
    u[bad] = gen.choice([np.nan, np.inf, -np.inf], size=int(bad.sum()))
    huge = (gen.random(5000) < 0.02) & ~bad
    u[huge] = gen.choice([-1.0, 1.0], size=int(huge.sum())) * 10.0 ** gen.uniform(100, 308, int(huge.sum()))
    p = model()
    y = p.run(u)
    assert np.all(np.isfinite(y)) and np.all(np.abs(y) <= p.span)
    held = y[1:] == y[:-1]
    assert np.all(held[bad[1:]])
    assert p.fault_count == int(bad.sum())
    # huge finite values saturate (clamped into [u_min, u_max]): not faults
    q = model()
    for v in (1e308, -1e308, 1.7976931348623157e308):
        q.apply(v)
        assert not q.fault
    assert q.output == q.span  # the last one: positive saturation
    q.apply(math.nan)
    assert q.fault and q.output == q.span and q.fault_count == 1
    q.apply(0.3)
    assert not q.fault
    q.reset(math.nan)
    assert q.fault and q.output == -q.span
    # Cnia: huge desired outputs saturate, NaN holds u and commits nothing
    c = _core.Cnia(model())
    assert c.step(1e300) == 1.5 and c.saturated and not c.fault
    assert c.step(-1e300) == -0.5 and c.saturated
    c.step(0.3)
    u0, y0 = c.model.input, c.model.output
    assert c.step(math.nan) == u0 and c.fault and c.iterations == 0 and c.model.output == y0
    uu = c.run(np.array([0.1, np.inf, -np.inf, 0.2]))
    assert uu[1] == uu[0] == uu[2] and c.fault_count == 3 and not c.fault


def test_use_before_init_raises():
    for cls in (_core.Preisach, _core.Cnia):
        obj = cls.__new__(cls)
        for name in ("step", "run", "reset", "fault", "fault_count", "config"):
            with pytest.raises(TypeError, match="__init__"):
                member = getattr(obj, name)
                member(*(() if name == "reset" else (np.zeros(2),) if name == "run" else (0.1,)))
    with pytest.raises(TypeError, match="__init__"):
        _core.Preisach.Config.__new__(_core.Preisach.Config).everett  # noqa: B018


def test_cnia_keeps_its_model_alive_and_writes_it():
    c = _core.Cnia(model(), eps=1e-3)
    gc.collect()
    u = c.step(1.0)
    assert c.model.input == u and abs(c.model.output - 1.0) <= 1e-3 and c.tolerance == 1e-3
    p = model()
    c = _core.Cnia(p)
    assert c.model is p and c.tolerance == pytest.approx(0.002 * 2 * p.span)
    c.step(0.5)
    c.reset()
    assert p.output == -p.span and c.fault_count == 0
    c.configure(_core.Cnia.Config(rel_eps=0.01))
    assert c.tolerance == pytest.approx(0.01 * 2 * p.span)


# -- the inversion -------------------------------------------------------------------------------------------------
@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), rel=st.sampled_from([0.002, 0.01, 1e-5]), g=st.integers(2, 40))
def test_inversion_error_within_tolerance(seed, rel, g):
    """Random tables and random desired outputs inside the range: |Gamma(u) - f_d| <= tol on every step, never
    more evaluations than the cap (the memory of 64 never fills with such targets: no merge jumps)."""
    gen = testing.rng(seed)
    p = _core.Preisach(everett_table(gen, g, span=float(gen.uniform(0.1, 50.0))), -1.0, 3.0)
    c = _core.Cnia(p, rel_eps=rel, max_iterations=80)
    f = p.span * gen.uniform(-0.999, 0.999, 300)
    for fd in f:
        u = c.step(fd)
        assert -1.0 <= u <= 3.0 and c.iterations <= 80
        assert c.converged and not c.saturated
        assert abs(p.output - fd) <= c.tolerance
    assert p.merges == 0


@settings(max_examples=20)
@given(seed=st.integers(0, 2**32 - 1), cap=st.integers(1, 6))
def test_cnia_never_exceeds_its_cap(seed, cap):
    gen = testing.rng(seed)
    p = _core.Preisach(everett_table(gen, 16), 0.0, 1.0, max_memory=4)
    c = _core.Cnia(p, eps=1e-14, max_iterations=cap)
    for fd in gen.uniform(-2.0, 2.0, 200):
        c.step(fd)
        assert c.iterations <= cap
        assert 0.0 <= p.input <= 1.0


# -- core == reference -------------------------------------------------------------------------------------------
@settings(max_examples=10)
@given(seed=st.integers(0, 2**32 - 1), g=st.sampled_from([2, 7, 32, 128]), mm=st.sampled_from([2, 5, 64]))
def test_core_equals_reference_on_random_histories(seed, g, mm):
    gen = testing.rng(seed)
    table = everett_table(gen, g, span=float(gen.uniform(0.5, 20.0)))
    kw = dict(everett=table, u_min=-2.0, u_max=1.0, max_memory=mm)
    core, ref = _core.Preisach(**kw), reference.Preisach(**kw)
    u = -0.5 + 1.8 * np.sin(np.cumsum(gen.normal(0, 0.3, 4000))) * gen.uniform(0.2, 1.0, 4000)
    u[gen.random(4000) < 0.01] = np.nan
    a = core.run(u)
    b = np.array([ref.apply(v) for v in u])
    assert np.max(np.abs(a - b)) <= 1e-12 * core.span
    assert core.merges == ref.merges and core.fault_count == ref.fault_count
    np.testing.assert_allclose(core.memory, ref.memory, rtol=0, atol=1e-15)


@settings(max_examples=6)
@given(seed=st.integers(0, 2**32 - 1), g=st.sampled_from([5, 32, 128]))
def test_cnia_core_equals_reference(seed, g):
    gen = testing.rng(seed)
    table = everett_table(gen, g, span=2.0)
    core_m, ref_m = _core.Preisach(table, 0.0, 1.0), reference.Preisach(table, 0.0, 1.0)
    core, ref = _core.Cnia(core_m, rel_eps=0.002), reference.Cnia(ref_m, rel_eps=0.002)
    f = 2.0 * gen.uniform(-1.1, 1.1, 1500)
    ua = core.run(f)
    ub = np.array([ref.step(v) for v in f])
    assert np.max(np.abs(ua - ub)) <= 1e-12
    assert abs(core_m.output - ref_m.output) <= 1e-12 * core_m.span


# -- issue 20: core and reference take the same decisions -----------------------------------------------------------
MERGE_TABLE = np.array([[0, 0, 0, 0], [3, 0, 0, 0], [8, 2, 0, 0], [14, 6, 1, 0]], float)
MERGE_HISTORY = [11.2, -0.26, 3.3, 8.3, -3.74, -1.45]


def _same_state(pc, pr, c=None, r=None, memory=True):
    """Core and reference in the same state, to the bit (the rule of preisach.hpp's Decisions)."""
    assert pc.output == pr.output and pc.input == pr.input and pc.merges == pr.merges
    assert not memory or pc.memory.tobytes() == pr.memory.tobytes()
    if c is not None:
        assert (c.iterations, c.converged, c.saturated, c.fault) == (r.iterations, r.converged, r.saturated, r.fault)


@pytest.mark.parametrize("target", [-2.79, -6.0])
def test_cnia_after_a_merge_takes_the_reference_decision(target):
    """max_memory = 2: the last reversal merges the innermost loop and its branch jumps past the target (no input
    reaches it). Both commit u0 (y0 nearer the target, -2.79) or the double next to u0 (the merged branch's start
    nearer, -6.0); before, they reached u 1-3 ulp apart on either side of the jump (outputs -1.45 and -6.56)."""
    pc, pr = _core.Preisach(MERGE_TABLE, -1.0, 1.0, 2), reference.Preisach(MERGE_TABLE, -1.0, 1.0, 2)
    c, r = _core.Cnia(pc, rel_eps=1e-6), reference.Cnia(pr, rel_eps=1e-6)
    for f in MERGE_HISTORY:
        assert c.step(f) == r.step(f)
        _same_state(pc, pr, c, r)
    u0, y0 = pr.input, pr.output
    u1 = math.nextafter(u0, -math.inf)
    assert pr.would_merge(u1) and pc.merges == 1
    jump = pr.trial(u1)
    assert jump < target < y0
    assert c.step(target) == r.step(target)
    _same_state(pc, pr, c, r)
    assert not c.converged and not c.saturated and c.iterations == 2
    nearer = u0 if y0 - target <= target - jump else u1
    assert pc.input == nearer and pc.merges == (1 if nearer == u0 else 2)


def test_a_total_above_half_the_largest_double_stays_exact():
    """E_T > DBL_MAX / 2: the reference formed 2 P - E_T, overflowed and clamped to E_T (1.7e308 against the
    core's 3.4e307 at u = 0.2). Scaling a table by a power of two scales every operation exactly, so the outputs
    of the scaled table are the scaled outputs, bit for bit, in both."""
    scale = 2.0**1020  # E_T = 14 2^1020 = 1.57e308
    big = MERGE_TABLE * scale
    assert big[3, 0] > np.finfo(float).max / 2
    u = np.concatenate([[0.2], testing.rng(20).uniform(-1.2, 1.2, 500)])
    small_out = reference.Preisach(MERGE_TABLE, -1.0, 1.0).run(u)
    for impl in (_core.Preisach, reference.Preisach):
        p = impl(big, -1.0, 1.0, 3)
        q = impl(MERGE_TABLE, -1.0, 1.0, 3)
        got = p.run(u)
        assert got.tobytes() == (q.run(u) * scale).tobytes()
        np.testing.assert_array_equal(q.run(u[:0]), [])
    assert _core.Preisach(big, -1.0, 1.0).apply(0.2) == reference.Preisach(big, -1.0, 1.0).apply(0.2)
    assert np.all(np.abs(small_out) <= 14.0)


def test_a_total_at_the_top_of_the_range_is_refused_by_both():
    top = MERGE_TABLE * (reference.preisach.TOTAL_MAX / 14.0)
    top[3, 0] = math.nextafter(reference.preisach.TOTAL_MAX, math.inf)
    for impl in (_core.Preisach, reference.Preisach):
        with pytest.raises(ValueError, match=r"^everett: "):
            impl(top, -1.0, 1.0)
    top[3, 0] = reference.preisach.TOTAL_MAX
    assert _core.Preisach(top, -1.0, 1.0).apply(1.0) == reference.Preisach(top, -1.0, 1.0).apply(1.0) == top[3, 0]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("at", [(0, 3), (1, 2), (0, 1)])
def test_non_finite_entries_above_the_diagonal_are_refused(bad, at):
    """Issue 20: a NaN the model never reads was accepted (and read back), then refused by flexctl.export."""
    t = MERGE_TABLE.copy()
    t[at] = bad
    res = _core.Preisach.validate(_core.Preisach.Config(t, -1.0, 1.0))
    assert not res and res.field == "everett" and res.status == _core.Status.NotFinite
    for impl in (_core.Preisach, reference.Preisach):
        with pytest.raises(ValueError, match=r"^everett: "):
            impl(t, -1.0, 1.0)


_LOWER = {g: np.tri(g, g, -1) for g in range(2, 19)}


def _random_case(gen):
    """A random valid table (sizes 2..18, some zero masses, a random magnitude), range and memory 1..4."""
    g = int(gen.integers(2, 19))
    m = gen.exponential(1.0, (g, g)) * _LOWER[g]
    m[gen.random((g, g)) < gen.uniform(0.0, 0.6)] = 0.0
    m[g - 1, 0] += 1.0  # E_T > 0
    # E(i, j) = sum of m[p, q] over j <= q < p <= i (reference.preisach.everett_from_masses without its copies)
    e = np.cumsum(np.cumsum(m, axis=0)[:, ::-1], axis=1)[:, ::-1] * 10.0 ** gen.uniform(-8.0, 8.0)
    lo = float(gen.uniform(-3.0, 1.0))
    return e, lo, lo + float(gen.exponential(2.0)) + 1e-3, int(gen.integers(1, 5))


def _targets(gen, span, mm):
    """Nested alternating targets (the memory fills after mm reversals and merges after), then targets just past
    the output in either direction (into a merge's jump), with saturating ones mixed in."""
    n = mm + 3
    amp = np.sort(gen.uniform(0.05, 1.0, n))[::-1]
    f = span * amp * np.where(np.arange(n) % 2 == 0, 1.0, -1.0) * gen.choice([-1.0, 1.0])
    tail = gen.random(n) < 0.35
    f[tail] = span * gen.uniform(-1.1, 1.1, int(tail.sum()))
    return f


def merge_fuzz(n_tables: int, seed: int) -> int:
    """n_tables random tables, memories 1..4, random Cnia settings and histories: the core and the reference
    refuse alike (memory 1) or agree to the bit on every output, input, memory and flag, merges included."""
    gen = testing.rng(seed)
    merges = gaps = 0
    for _ in range(n_tables):
        e, lo, hi, mm = _random_case(gen)
        if mm == 1:
            for impl in (_core.Preisach, reference.Preisach):
                with pytest.raises(ValueError, match=r"^max_memory: "):
                    impl(e, lo, hi, mm)
            continue
        pc, pr = _core.Preisach(e, lo, hi, mm), reference.Preisach(e, lo, hi, mm)
        kw = dict(rel_eps=float(gen.choice([1e-12, 1e-6, 1e-3, 2e-3])),
                  max_iterations=int(gen.choice([1, 2, 3, 8, 60])))
        c, r = _core.Cnia(pc, **kw), reference.Cnia(pr, **kw)
        for f in _targets(gen, pc.span, mm):
            before, u0 = pr.merges, pr.input
            u = c.step(f)
            assert u == r.step(f)
            _same_state(pc, pr, c, r, memory=False)
            merges += pr.merges > before
            # a jump past the target: u0 or its neighbour committed after the probe
            gaps += (not r.converged and not r.saturated and r.iterations == 2
                     and u in (u0, math.nextafter(u0, math.inf), math.nextafter(u0, -math.inf)))
        _same_state(pc, pr)
        for u in gen.uniform(lo - 0.1, hi + 0.1, 2):  # the model driven directly from that state
            assert pc.apply(u) == pr.apply(u)
        _same_state(pc, pr)
    return merges, gaps


def test_merge_and_branch_decisions_core_equals_reference():
    merges, gaps = merge_fuzz(1500, seed=2001)
    assert merges > 200 and gaps > 40  # it reaches the merges and the jumps it is about (303, 77: seeded)


@pytest.mark.slow
def test_merge_and_branch_decisions_core_equals_reference_1e5_tables():
    merges, gaps = merge_fuzz(100_000, seed=2002)
    assert merges > 15_000 and gaps > 3_000  # (19 993 and 5 749: seeded)
