"""flexctl.reference.Cnia, the continuous numerical inversion of a Preisach model (Xu & Meckl, eq. 2: find u with
|Gamma[u, xi] - f_d| < eps): the tolerance met within the iteration cap, saturation and fault flags, few
iterations by default on a smooth table, and the rejected configurations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_preisach_reference import FAST, SEEDS, _rejected, random_model, random_table

from flexctl import _testing
from flexctl.reference import Cnia, Preisach


@FAST
@given(SEEDS, st.sampled_from([1e-2, 2e-3, 1e-4]))
def test_cnia_meets_the_tolerance_within_the_cap(seed, rel):
    gen = _testing.rng(seed)
    p, e, lo, hi = random_model(gen)
    c = Cnia(p, rel_eps=rel, max_iterations=60)
    assert c.tolerance == pytest.approx(rel * 2 * p.span)
    for f in gen.uniform(-p.span, p.span, 60):  # at most 60 reversals: the memory (64) never fills
        u = c.step(float(f))
        assert lo <= u <= hi and p.input == u
        assert 0 <= c.iterations <= 60
        assert c.converged and not c.saturated
        assert abs(p.output - f) <= c.tolerance
    assert p.merges == 0


def test_cnia_saturates_and_flags():
    gen = _testing.rng(13)
    p, e, lo, hi = random_model(gen)
    c = Cnia(p, eps=1e-3 * p.span)
    assert c.step(2 * p.span) == hi and c.saturated and not c.converged and c.iterations == 1
    assert p.output == p.span
    assert c.step(-2 * p.span) == lo and c.saturated and c.iterations == 1
    assert p.output == -p.span
    # at the range end within the tolerance: not saturated
    assert c.step(p.span - 0.5e-3 * p.span) == hi and not c.saturated and c.converged
    # already there: no iteration
    assert c.step(p.output) == hi and c.iterations == 0
    u = p.input
    assert c.step(math.nan) == u and c.fault and c.fault_count == 1 and c.iterations == 0
    c.step(0.0)
    assert not c.fault and c.fault_count == 1 and abs(p.output) <= c.tolerance


def test_cnia_iteration_cap_holds():
    gen = _testing.rng(17)
    p, e, lo, hi = random_model(gen)
    for cap in (1, 2, 3):
        c = Cnia(p, eps=1e-13 * p.span, max_iterations=cap)
        for f in gen.uniform(-0.9 * p.span, 0.9 * p.span, 30):
            u = c.step(float(f))
            assert c.iterations <= cap and lo <= u <= hi
            if not c.converged:
                assert abs(p.output - f) > c.tolerance


def test_cnia_default_and_illinois_is_fast_on_smooth_tables():
    from flexctl import hysteresis as hy

    e, lo, hi = hy.pzt_everett(32)
    p = Preisach(e, lo, hi)
    c = Cnia(p)
    assert c.tolerance == pytest.approx(0.002 * 2 * 50.0)
    its = []
    for f in hy.decaying_triangle(45.0, 4, 200):
        c.step(float(f))
        its.append(c.iterations)
        assert abs(p.output - f) <= c.tolerance
    assert max(its) <= 12 and np.mean(its) < 4


def test_bad_cnia_configs():
    p = Preisach(random_table(_testing.rng(29), 5), 0, 1)
    _rejected(lambda: Cnia(p, eps=0.0), "eps", "OutOfRange")
    _rejected(lambda: Cnia(p, eps=-1.0), "eps", "OutOfRange")
    _rejected(lambda: Cnia(p, eps=math.nan), "eps", "NotFinite")
    _rejected(lambda: Cnia(p, rel_eps=-0.1), "rel_eps", "OutOfRange")
    _rejected(lambda: Cnia(p, rel_eps=math.inf), "rel_eps", "NotFinite")
    _rejected(lambda: Cnia(p, rel_eps=0.0), "eps", "OutOfRange")
    _rejected(lambda: Cnia(p, eps=0.1, max_iterations=0), "max_iterations", "OutOfRange")
    _rejected(lambda: Cnia(p, eps=0.1, max_iterations=201), "max_iterations", "OutOfRange")
    with pytest.raises(ValueError, match="^eps: "):
        Cnia(p, eps=0.1, rel_eps=0.1)
    with pytest.raises(TypeError, match="^model: "):
        Cnia(object(), eps=0.1)
    assert Cnia(p).tolerance == pytest.approx(0.004 * p.span)
    assert Cnia(p, eps=0.25).tolerance == 0.25
