"""Core and reference take every discrete decision alike where it is closest to going either way.

The contract tests compare core and reference on random inputs, where a decision (fault, saturation, branch) is
rarely within a rounding of its threshold. Here every registry row with run-time inputs is driven exactly at its
thresholds: entries at the storable input bound, one ulp inside it and one ulp beyond (the fault decision), and
inputs scaled until the outputs ride their limits (the saturation decision). Core and reference must fault on the
same steps and agree to the registry's 1e-12 on every output. tests/test_preisach_core.py does the same for the
merge and branch decisions of the hysteresis model and its inverse, over 1e5 random tables.
"""

from __future__ import annotations

import numpy as np
import pytest
from contract import MAX, WITH_INPUTS, out, rel_err

from flexctl import _testing as testing

BOUNDED = [r for r in WITH_INPUTS if hasattr(r.make("core"), "input_bound")]


def replay(row, impl, inp, t):
    obj = row.make(impl)
    ys, flags = [], []
    for i in range(t):
        ys.append(out(obj.step(*row.args(inp, i))))
        flags.append(bool(obj.fault))
    return np.array(ys), np.array(flags)


def scaled(inp, s):
    """The input record (an array, or a tuple/list of them) times s."""
    return type(inp)(scaled(a, s) for a in inp) if isinstance(inp, (tuple, list)) else np.asarray(inp) * s


def at_the_bound(bound: float) -> list[float]:
    """The values on either side of a threshold b, both signs: b one ulp inside, b, one ulp beyond."""
    vals = []
    for b in (bound, -bound):
        vals += [np.nextafter(b, 0.0), b, np.nextafter(b, np.copysign(np.inf, b))]
    return [float(v) for v in vals]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("row", BOUNDED, ids=[r.id for r in BOUNDED])
def test_the_fault_decision_at_the_input_bound(row, seed):
    t = 600
    gen = testing.rng(seed)
    inp = row.inputs(gen, t)
    bounds = np.unique(np.atleast_1d(row.make("core").input_bound))
    values = [v for b in bounds for v in at_the_bound(float(b))]
    steps = gen.choice(np.arange(20, t), size=120, replace=False)
    for k, i in enumerate(steps):
        row.poison(gen, inp, int(i), values[k % len(values)])
    (yc, fc), (yr, fr) = replay(row, "core", inp, t), replay(row, "reference", inp, t)
    np.testing.assert_array_equal(fc, fr)
    assert fc.any(), "no step faulted: the bound was not reached"
    assert rel_err(yc, yr) <= 1e-12


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("scale", [1e3, 1e9])
@pytest.mark.parametrize("row", WITH_INPUTS, ids=[r.id for r in WITH_INPUTS])
def test_the_saturation_decision_on_inputs_that_ride_the_limits(row, scale):
    t = 600
    inp = row.inputs(testing.rng(7), t)
    inp = scaled(inp, scale)
    lo, hi = row.limits(row.good)
    (yc, fc), (yr, fr) = replay(row, "core", inp, t), replay(row, "reference", inp, t)
    np.testing.assert_array_equal(fc, fr)
    assert rel_err(yc, yr) <= 1e-12
    at_limit = np.isclose(yc, np.broadcast_to(lo, yc.shape), rtol=0, atol=0) | (yc == np.broadcast_to(hi, yc.shape))
    real_limits = np.all(np.abs(lo) < MAX) and np.all(np.abs(hi) < MAX)  # -MAX, MAX: "no limit", never reached
    if real_limits and row.id not in ("preisach", "cnia"):
        assert at_limit.any(), "no output reached its limit: the saturation decision was not exercised"
