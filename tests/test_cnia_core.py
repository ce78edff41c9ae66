"""flexctl._core.Cnia, the continuous numerical inversion of a Preisach model, through Python: argument errors
name their parameter, the model must be an initialised core Preisach that the inverse keeps alive, the inversion
meets its tolerance within its cap, and the core agrees with flexctl.reference.Cnia (random targets, and after a
merge)."""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest
from contract import CNIA_MODEL, INF, NAN, SHAPE, VALUE, Row, everett_table, example_values, scalar_poison
from hypothesis import given, settings
from hypothesis import strategies as st
from test_preisach_core import GOOD, MERGE_TABLE, _same_state, model

from flexctl import _core, reference
from flexctl import _testing as testing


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


MERGE_HISTORY = [11.2, -0.26, 3.3, 8.3, -3.74, -1.45]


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


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
def cnia_make(impl: str, kw: dict):
    model = (_core.Preisach if impl == "core" else reference.Preisach)(**CNIA_MODEL)
    return (_core.Cnia if impl == "core" else reference.Cnia)(model, **kw)


def cnia_inputs(gen, t):
    """Random desired outputs over the reachable range and a little past it (saturation)."""
    return 2.0 * gen.uniform(-1.05, 1.05, t)


CNIA_INVALID = (
    ("eps", dict(eps=-1e-3, rel_eps=None), VALUE, "both"),
    ("eps", dict(eps=NAN, rel_eps=None), VALUE, "both"),
    ("eps", dict(eps=INF, rel_eps=None), VALUE, "both"),
    ("eps", dict(eps=0.0, rel_eps=None), VALUE, "both"),  # eps <= 0 (and no rel_eps)
    ("rel_eps", dict(rel_eps=-0.1), VALUE, "both"),
    ("rel_eps", dict(rel_eps=NAN), VALUE, "both"),
    ("rel_eps", dict(rel_eps=INF), VALUE, "both"),
    ("eps", dict(rel_eps=0.0), VALUE, "both"),  # a zero tolerance
    ("max_iterations", dict(max_iterations=0), VALUE, "both"),
    ("max_iterations", dict(max_iterations=201), VALUE, "both"),
    ("eps", dict(eps=1e-3, rel_eps=0.01), SHAPE, "both"),  # both given
)

CNIA = Row(
    id="cnia",
    core=_core.Cnia,
    reference=reference.Cnia,
    good=dict(eps=None, rel_eps=0.002, max_iterations=60),
    invalid=CNIA_INVALID,
    limits=lambda cfg: (CNIA_MODEL["u_min"], CNIA_MODEL["u_max"]),
    inputs=cnia_inputs,
    poison=scalar_poison,
    method_args={"step": (0.0,), "run": (np.zeros(4),), "reset": (0.0,)},
    factory=cnia_make,
)


ROWS = (CNIA,)


def test_example_shows_what_it_says():
    """examples/07_cnia.py (mirrored by its C++ twin, tests/test_examples.py): the inverse within its tolerance."""
    v = example_values("cnia")
    assert 0 < v["max_error"][0] <= v["tolerance"][0]
