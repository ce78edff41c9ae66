"""flexctl._core.Preisach through Python: argument errors name their parameter, faults hold, the binding is safe
before ``__init__``, and the core agrees with the numpy reference (flexctl.reference) on long random histories and
takes the same merge and branch decisions, Cnia driving it. Cnia's own tests: test_cnia_core.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from contract import INF, NAN, SHAPE, VALUE, Row, everett_table, example_values, scalar_poison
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
    (dict(u_min=2.0), ValueError, "u_min"),  # an inverted pair blames its min side
    (dict(u_min=-math.inf), ValueError, "u_min"),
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


# -- issue 20: core and reference take the same decisions -----------------------------------------------------------
MERGE_TABLE = np.array([[0, 0, 0, 0], [3, 0, 0, 0], [8, 2, 0, 0], [14, 6, 1, 0]], float)


def _same_state(pc, pr, c=None, r=None, memory=True):
    """Core and reference in the same state, to the bit (the rule of preisach.hpp's Decisions)."""
    assert pc.output == pr.output and pc.input == pr.input and pc.merges == pr.merges
    assert not memory or pc.memory.tobytes() == pr.memory.tobytes()
    if c is not None:
        assert (c.iterations, c.converged, c.saturated, c.fault) == (r.iterations, r.converged, r.saturated, r.fault)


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


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
PREISACH_TABLE = everett_table(testing.rng(801), 32)
PREISACH_GOOD = dict(everett=PREISACH_TABLE, u_min=-1.0, u_max=2.0, max_memory=8)


def with_entry(i, j, v, table=PREISACH_TABLE):
    t = table.copy()
    t[i, j] = v
    return t


def preisach_inputs(gen, t):
    """Nested loops of every size (the memory of 8 fills and merges), and excursions past both ends."""
    phase = np.cumsum(gen.normal(0.0, 0.15, t))
    return 0.5 + 1.7 * np.sin(phase) * (0.3 + 0.7 * np.abs(np.sin(0.01 * np.arange(t)))) + 0.05 * gen.normal(size=t)


PREISACH_INVALID = (
    ("everett", dict(everett=PREISACH_TABLE[:1, :1]), VALUE, "both"),  # G = 1
    ("everett", dict(everett=np.zeros((3, 4))), SHAPE, "both"),
    ("everett", dict(everett=np.zeros(5)), SHAPE, "both"),
    ("everett", dict(everett=np.subtract.outer(np.arange(129.0), np.arange(129.0)).clip(0.0) ** 2), SHAPE, "both"),
    ("everett", dict(everett=with_entry(7, 3, NAN)), VALUE, "both"),
    ("everett", dict(everett=with_entry(31, 0, INF)), VALUE, "both"),
    ("everett", dict(everett=with_entry(5, 5, 1e-9)), VALUE, "both"),  # diagonal not 0
    ("everett", dict(everett=-PREISACH_TABLE), VALUE, "both"),  # E_T < 0
    ("everett", dict(everett=with_entry(13, 12, -1e-3)), VALUE, "both"),  # negative diagonal half-cell
    ("everett", dict(everett=with_entry(20, 4, PREISACH_TABLE[20, 4] - 0.1)), VALUE, "both"),  # not monotone
    ("u_min", dict(u_min=NAN), VALUE, "both"),
    ("u_min", dict(u_min=-INF), VALUE, "both"),
    ("u_max", dict(u_max=INF), VALUE, "both"),
    ("u_max", dict(u_max=NAN), VALUE, "both"),
    ("u_min", dict(u_min=2.0), VALUE, "both"),  # u_min == u_max
    ("u_min", dict(u_min=3.0), VALUE, "both"),
    ("u_max", dict(u_min=-1.5e308, u_max=1.5e308), VALUE, "both"),  # the grid step overflows
    ("max_memory", dict(max_memory=1), VALUE, "both"),
    ("max_memory", dict(max_memory=65), VALUE, "both"),
)

PREISACH = Row(
    id="preisach",
    core=_core.Preisach,
    reference=reference.Preisach,
    good=PREISACH_GOOD,
    invalid=PREISACH_INVALID,
    limits=lambda cfg: (-cfg["everett"][-1, 0], cfg["everett"][-1, 0]),
    inputs=preisach_inputs,
    poison=scalar_poison,
    method_args={"apply": (0.5,), "step": (0.5,), "trial": (0.5,), "run": (np.zeros(4),), "reset": (0.0,)},
)


ROWS = (PREISACH,)


def test_example_shows_what_it_says():
    """examples/06_preisach.py (mirrored by its C++ twin, tests/test_examples.py): nested loops closing exactly, the memory wiped out at the end."""
    v = example_values("preisach")
    assert v["y"][0] == 0.5
    assert v["y"][-1] == -0.5
    assert v["memory"][-1] == 0
