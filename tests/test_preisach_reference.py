"""flexctl.reference.Preisach / RelayGrid: the classical Preisach properties, closed forms and the rejected
configurations (Xu & Meckl, Fig. 1 and eq. 2; Mayergoyz's classical model). Its inverse: test_cnia_reference.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _testing
from flexctl._contract import ConfigError
from flexctl.hysteresis import cell_masses, everett_from_masses
from flexctl.reference import Preisach
from flexctl.reference.preisach import RelayGrid

SEEDS = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=40, deadline=None)


def random_table(gen, g=None, sparse=0.3):
    """A valid table: non-negative cell masses, some of them exactly 0 (flat branches)."""
    g = int(gen.integers(2, 13)) if g is None else g
    m = np.tril(gen.uniform(0.0, 1.0, (g, g)), -1)
    m[gen.random((g, g)) < sparse] = 0.0
    m[g - 1, g - 2] += 0.1  # E_T > 0 whatever the zeros
    return everett_from_masses(m)


def random_model(gen, **kw):
    e = random_table(gen)
    lo = float(gen.uniform(-5.0, 0.0))
    hi = lo + float(gen.uniform(0.5, 10.0))
    return Preisach(e, lo, hi, **kw), e, lo, hi


def random_inputs(gen, lo, hi, n, nodes=None):
    """Random walk of reversals: node values, arbitrary values, repeats and out-of-range values."""
    out = []
    for _ in range(n):
        r = gen.random()
        if nodes is not None and r < 0.4:
            out.append(float(nodes[gen.integers(0, nodes.size)]))
        elif r < 0.5 and out:
            out.append(out[-1])  # no movement
        elif r < 0.55:
            out.append(float(gen.choice([lo - 1.0, hi + 1.0])))  # saturation
        else:
            out.append(float(gen.uniform(lo, hi)))
    return out


def assert_memory_invariants(model):
    s = np.concatenate([[model.u_min], model.memory])
    maxima, minima = s[1::2], s[0::2]
    assert np.all(np.diff(maxima) < 0), s
    assert np.all(np.diff(minima) > 0), s
    for k in range(1, s.size):
        if k % 2:  # a maximum above the minimum before it
            assert s[k] > s[k - 1]
        else:
            assert s[k] < s[k - 1]
    u = model.input
    if s.size > 1:
        inner = sorted(s[-2:])
        assert inner[0] <= u <= inner[1], (s, u)
    assert -model.span <= model.output <= model.span


# -- closed forms -------------------------------------------------------------------------------------------
def test_two_node_table_is_a_reversible_linear_map():
    # one diagonal half-cell with E(1, 0) = 1 on [0, 1]: E(a, b) = a - b, so y = 2 u - 1 on every branch
    p = Preisach(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.0, 1.0)
    assert p.output == -1.0 and p.memory.size == 0 and p.span == 1.0
    for u in (0.3, 0.8, 0.55, 0.9, 0.1, 0.6):
        assert p.apply(u) == pytest.approx(2 * u - 1, abs=1e-15)


def test_three_node_table_by_hand():
    # nodes 0, 0.5, 1; masses a = m[1,0], b = m[2,1] (half-cells), c = m[2,0] (the square)
    a, b, c = 0.2, 0.3, 0.5
    e = np.array([[0.0, 0.0, 0.0], [a, 0.0, 0.0], [a + b + c, b, 0.0]])
    p = Preisach(e, 0.0, 1.0)
    assert p.apply(1.0) == pytest.approx(a + b + c, abs=1e-15)  # positive saturation: +E_T
    assert p.memory.size == 0
    # down to 0.5: relays (0.5, 0) and (1, 0) stay up, (1, 0.5) goes down
    assert p.apply(0.5) == pytest.approx(a - b + c, abs=1e-15)
    np.testing.assert_array_equal(p.memory, [1.0])
    # up to 0.75: E(0.75, 0.5) = b (fa - fb) = b/2 on the half-cell, P = a + c + b/2
    assert p.apply(0.75) == pytest.approx(a + c, abs=1e-15)
    np.testing.assert_array_equal(p.memory, [1.0, 0.5])
    # the square cell interpolates bilinearly: E(0.75, 0.25) = (a + b + c + a + b)/4 ... check via everett()
    x = p.everett(0.75, 0.25)
    assert x == pytest.approx(0.25 * (e[1, 0] + e[2, 0] + e[1, 1] + e[2, 1]), abs=1e-15)


def test_nodes_are_exact_and_interpolation_continuous():
    gen = _testing.rng()
    p, e, lo, hi = random_model(gen)
    nodes = p.nodes
    g = nodes.size
    for i in range(g):
        for j in range(i + 1):
            assert p.everett(nodes[i], nodes[j]) == pytest.approx(e[i, j], abs=1e-13 * e[-1, 0])
    # continuity across the cell boundaries and the diagonal
    for _ in range(200):
        b = gen.uniform(lo, hi)
        a = gen.uniform(b, hi)
        d = 1e-9 * (hi - lo)
        assert abs(p.everett(min(a + d, hi), b) - p.everett(a, b)) < 1e-6 * e[-1, 0]
        assert abs(p.everett(a, max(b - d, lo)) - p.everett(a, b)) < 1e-6 * e[-1, 0]


def test_cell_masses_and_tables_are_inverse():
    gen = _testing.rng()
    e = random_table(gen, 9)
    np.testing.assert_allclose(everett_from_masses(cell_masses(e)), e, atol=1e-13)
    assert np.all(cell_masses(e)[np.tril_indices(9, -1)] >= 0)
    assert cell_masses(e).sum() == pytest.approx(e[-1, 0], rel=1e-13)


def test_entries_above_the_diagonal_are_never_read():
    gen = _testing.rng(3)
    e = random_table(gen, 7)
    junk = e + np.triu(gen.uniform(-1e300, 1e300, (7, 7)), 1)  # finite junk: accepted, never read
    a, b = Preisach(e, -1.0, 1.0), Preisach(junk, -1.0, 1.0)
    u = random_inputs(gen, -1.0, 1.0, 300)
    np.testing.assert_array_equal(a.run(u), b.run(u))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_entries_are_refused_above_the_diagonal_too(bad):
    """Issue 20: a NaN the model never reads was accepted, read back, and then refused by flexctl.export."""
    e = random_table(_testing.rng(4), 7)
    for i, j in [(0, 6), (2, 3), (5, 6)]:
        t = e.copy()
        t[i, j] = bad
        _rejected(lambda: Preisach(t, -1.0, 1.0), "everett", "NotFinite")


# -- relay grid == Everett formula on the nodes ----------------------------------------------------------------
@FAST
@given(SEEDS)
def test_relay_grid_equals_everett_formula_on_nodes(seed):
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    r = RelayGrid(e, lo, hi)
    nodes = p.nodes
    np.testing.assert_array_equal(r.nodes, nodes)
    for u in nodes[gen.integers(0, nodes.size, 300)]:
        assert abs(p.apply(u) - r.apply(u)) <= 1e-12 * p.span
    assert r.weight.sum() == pytest.approx(p.span, rel=1e-12)


# -- the classical properties ------------------------------------------------------------------------------
@FAST
@given(SEEDS)
def test_forc_identity(seed):
    # y(alpha) - y(alpha, beta) = 2 E(alpha, beta), on and off the nodes
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    for _ in range(10):
        alpha = float(gen.uniform(lo, hi))
        p.reset()
        y_a = p.apply(alpha)
        for beta in np.sort(gen.uniform(lo, alpha, 5))[::-1]:
            y_ab = p.apply(float(beta))
            assert y_a - y_ab == pytest.approx(2.0 * p.everett(alpha, beta), abs=1e-12 * p.span)


@FAST
@given(SEEDS)
def test_wiping_out(seed):
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    hist = [float(x) for x in gen.uniform(lo, lo + 0.8 * (hi - lo), 30)]
    p.run(hist)
    # above every past maximum: the memory is wiped, the state is the major ascending branch
    top = float(gen.uniform(max(hist), hi))
    y = p.apply(top)
    assert p.memory.size == 0
    fresh = Preisach(e, lo, hi)
    assert y == pytest.approx(fresh.apply(top), abs=1e-12 * p.span)
    # then any history inside, then below every minimum since top: only top is remembered
    p.run([float(x) for x in gen.uniform(lo + 0.2 * (hi - lo), top, 20)])
    bottom = lo + 0.1 * (hi - lo)
    y = p.apply(bottom)
    np.testing.assert_array_equal(p.memory, [top])
    assert y == pytest.approx(fresh.apply(bottom), abs=1e-12 * p.span)


@FAST
@given(SEEDS)
def test_return_point_memory(seed):
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    p.run(random_inputs(gen, lo, hi, 20))
    u1 = float(gen.uniform(lo + 0.5 * (hi - lo), hi))
    p.apply(lo + 0.45 * (hi - lo))
    y1 = p.apply(u1)  # reached ascending: a reversal point once the input turns
    mem1 = p.memory
    assert mem1.size % 2 == 0  # ascending: the last stored extremum (if any) is a minimum
    floor = mem1[-1] if mem1.size else lo
    u2 = float(gen.uniform(floor, u1))  # above it, so the loop's descent wipes nothing older
    p.apply(u2)
    # any excursion confined to [u2, u1], then back to u1: the state at u1 is restored
    p.run([float(x) for x in gen.uniform(u2, u1, 15)])
    assert p.apply(u1) == pytest.approx(y1, abs=1e-12 * p.span)
    np.testing.assert_array_equal(p.memory, mem1)


@FAST
@given(SEEDS)
def test_congruency_of_minor_loops(seed):
    gen = _testing.rng(seed)
    e = random_table(gen)
    lo, hi = 0.0, 1.0
    u1, u2 = 0.6, 0.4
    cycle = np.concatenate([np.linspace(u1, u2, 9), np.linspace(u2, u1, 9)[1:]])
    loops = []
    for _ in range(2):
        p = Preisach(e, lo, hi)
        p.run(random_inputs(gen, lo, hi, 15))
        # a maximum above u1 and a minimum below u2, then up to u1: the loop's reference
        p.apply(float(gen.uniform(0.7, 1.0)))
        p.apply(float(gen.uniform(0.0, 0.3)))
        y = p.run(cycle)
        loops.append(y - y[0])
    np.testing.assert_allclose(loops[0], loops[1], atol=1e-12)


@FAST
@given(SEEDS)
def test_branches_are_monotone(seed):
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    for _ in range(6):
        start = p.input
        target = float(gen.uniform(lo, hi))
        y = p.run(np.linspace(start, target, 40))
        if target > start:
            assert np.all(np.diff(y) >= -1e-12 * p.span)
        else:
            assert np.all(np.diff(y) <= 1e-12 * p.span)


@FAST
@given(SEEDS)
def test_memory_invariants_and_table_linearity(seed):
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    for u in random_inputs(gen, lo, hi, 80, p.nodes):
        y = p.apply(u)
        assert_memory_invariants(p)
        assert p.input == min(max(u, lo), hi)
        assert float(np.sum(p.table_gradient() * e)) == pytest.approx(y, abs=1e-12 * p.span)
        assert p.trial(u) == y  # trial at the current input changes nothing


def test_trial_does_not_change_the_state_and_matches_apply():
    gen = _testing.rng(5)
    p, e, lo, hi = random_model(gen)
    for u in random_inputs(gen, lo, hi, 200, p.nodes):
        mem, y, inp, merges = p.memory, p.output, p.input, p.merges
        t = p.trial(u)
        np.testing.assert_array_equal(p.memory, mem)
        assert (p.output, p.input, p.merges) == (y, inp, merges)
        assert p.apply(u) == t


def test_bounded_memory_merges_the_innermost_loop():
    gen = _testing.rng(7)
    e = random_table(gen, 12)
    p = Preisach(e, -1.0, 1.0, max_memory=4)
    # a converging oscillation: each reversal adds an extremum, the memory is full after four
    amps = 0.95 * 0.8 ** np.arange(12)
    seq = [float(a * (-1) ** (k + 1)) for k, a in enumerate(amps)]
    lengths = []
    for u in seq:
        p.apply(u)
        lengths.append(p.memory.size)
        assert_memory_invariants(p)
    assert max(lengths) == 4
    # reversals at seq[2..11] (10); the first four fill the memory, then a merge (4 -> 2 + 1 = 3 extrema) and a
    # plain push alternate: 3 merges in the last six
    assert p.merges == 3
    assert lengths[5:] == [4, 3, 4, 3, 4, 3, 4]
    # the merge forgot the innermost loops: the outermost extrema are kept
    assert p.memory[0] == seq[1] and p.memory[1] == seq[2]
    full = Preisach(e, -1.0, 1.0)
    full.run(seq)
    assert full.merges == 0 and full.memory.size == len(seq) - 2  # seq[0] is no reversal, seq[11] is current
    p.reset()
    assert p.merges == 0 and p.memory.size == 0 and p.output == -p.span


def test_saturation_reset_and_faults():
    gen = _testing.rng(11)
    p, e, lo, hi = random_model(gen)
    assert p.output == -p.span and p.input == lo
    assert p.apply(hi + 100.0) == p.span and not p.fault  # clamped, not a fault
    assert p.input == hi and p.memory.size == 0
    y = p.apply(0.5 * (lo + hi))
    for bad in (math.nan, math.inf, -math.inf):
        assert p.apply(bad) == y and p.fault
    assert p.fault_count == 3 and p.input == 0.5 * (lo + hi)
    p.apply(lo)
    assert not p.fault and p.fault_count == 3 and p.output == pytest.approx(-p.span, abs=1e-12 * p.span)
    p.reset(0.5 * (lo + hi))
    fresh = Preisach(e, lo, hi)
    assert p.output == fresh.apply(0.5 * (lo + hi)) and p.fault_count == 0
    p.reset(math.nan)
    assert p.fault and p.output == -p.span and p.memory.size == 0
    assert p.step is not None and Preisach.step is Preisach.apply


# -- rejected configurations -------------------------------------------------------------------------------
def _rejected(fn, field, status):
    with pytest.raises(ConfigError) as exc:
        fn()
    assert exc.value.field == field and exc.value.status == status
    assert str(exc.value).startswith(f"{field}: ")


def test_bad_tables_are_rejected_naming_everett():
    e = random_table(_testing.rng(19), 6)
    bad = e.copy()
    bad[3, 1] = np.nan
    _rejected(lambda: Preisach(bad, 0, 1), "everett", "NotFinite")
    bad = e.copy()
    bad[2, 2] = 1e-3
    _rejected(lambda: Preisach(bad, 0, 1), "everett", "OutOfRange")
    bad = e.copy()
    bad[4, 1] = bad[4, 0] + 0.5  # E(4, 1) > E(4, 0): not monotone, a negative cell mass
    _rejected(lambda: Preisach(bad, 0, 1), "everett", "OutOfRange")
    bad = e.copy()
    bad[5, 0] = 0.0
    _rejected(lambda: Preisach(bad, 0, 1), "everett", "OutOfRange")  # E_T <= 0 (and a negative mass)
    _rejected(lambda: Preisach(-e, 0, 1), "everett", "OutOfRange")
    _rejected(lambda: Preisach(np.zeros((1, 1)), 0, 1), "everett", "OutOfRange")
    big = everett_from_masses(np.tril(np.ones((129, 129)), -1))
    _rejected(lambda: Preisach(big, 0, 1), "everett", "TooLong")
    Preisach(big[:128, :128], 0, 1)  # the capacity itself is fine
    # a mass of -tol/2 is rounding, accepted; -2 tol is not
    tol = 64 * np.finfo(float).eps * e[5, 0]
    for dm, ok in ((-0.5 * tol, True), (-2.0 * tol, False)):
        m = cell_masses(e)
        m[3, 1], m[4, 0] = 0.0, 0.5
        t = everett_from_masses(m)
        t[3, 1] += dm  # cells (3,1) and (4,0) get dm, (3,0) and (4,1) get -dm: only (3,1) can go negative
        if ok:
            Preisach(t, 0, 1)
        else:
            _rejected(lambda: Preisach(t, 0, 1), "everett", "OutOfRange")
    for shape in ((3,), (3, 4), (2, 2, 2)):
        with pytest.raises(ValueError, match="^everett: "):
            Preisach(np.zeros(shape), 0, 1)
    with pytest.raises(TypeError, match="^everett: "):
        Preisach("table", 0, 1)


def test_bad_ranges_and_memory():
    e = random_table(_testing.rng(23), 5)
    _rejected(lambda: Preisach(e, 1.0, 1.0), "u_min", "NotOrdered")  # an equal or inverted pair blames u_min
    _rejected(lambda: Preisach(e, 2.0, 1.0), "u_min", "NotOrdered")
    _rejected(lambda: Preisach(e, -math.inf, 1.0), "u_min", "NotFinite")
    _rejected(lambda: Preisach(e, math.nan, 1.0), "u_min", "NotFinite")
    _rejected(lambda: Preisach(e, 0.0, math.inf), "u_max", "NotFinite")
    _rejected(lambda: Preisach(e, -1e308, 1e308), "u_max", "NotFinite")  # h overflows
    _rejected(lambda: Preisach(e, 0, 1, max_memory=1), "max_memory", "OutOfRange")
    _rejected(lambda: Preisach(e, 0, 1, max_memory=65), "max_memory", "OutOfRange")
    assert Preisach(e, 0, 1).max_memory == 64 and Preisach(e, 0, 1, max_memory=2).max_memory == 2
    with pytest.raises(TypeError, match="^max_memory: "):
        Preisach(e, 0, 1, max_memory=2.5)


@FAST
@given(SEEDS)
def test_relay_grid_equals_the_compiled_core_on_nodes(seed):
    # the third implementation against the C++ one (the contract registry compares core and reference)
    from flexctl import _core

    gen = _testing.rng(seed)
    _, e, lo, hi = random_model(gen)
    r = RelayGrid(e, lo, hi)
    c = _core.Preisach(e, lo, hi)
    for u in r.nodes[gen.integers(0, r.nodes.size, 200)]:
        assert abs(c.apply(float(u)) - r.apply(u)) <= 1e-12 * r.span
