"""Extreme magnitudes in tables, generic over the contract registry (issue 20's family "extreme magnitudes in
tables"): every Config field of every row that takes an array (a table, a matrix, a vector of gains), and the
Preisach table behind the Cnia row, gets a huge entry (near the largest double), a subnormal one, -0.0, NaN and
+-inf, one position at a time (every position for the non-finite values), and whole tables scaled by powers of
two to the top and the bottom of the range. The core and the reference must both refuse, naming the same field,
or both accept and give the same outputs: to the bit for Preisach and Cnia (the rule of preisach.hpp's
Decisions: the same operations in the same order), to the registry's core == reference tolerance otherwise.

A new registry row (``ROWS`` of a tests/test_<stem>_core.py) whose Config takes an array is covered without anyone
listing it here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from contract import CNIA_MODEL, REGISTRY, out, rel_err

from flexctl import _core, reference
from flexctl import _testing as testing

BIG = float(np.finfo(np.float64).max)
TINY = 5e-324  # the smallest subnormal
#: entry values tried at a sample of positions (finite: the outputs are compared) and at every position
FINITE = (0.95 * BIG, -0.95 * BIG, TINY, -TINY, 2.2250738585072014e-308 / 3.0, -0.0)
NON_FINITE = (math.nan, math.inf, -math.inf)
#: whole-table scalings: near the top of the range and subnormal (powers of two: exact scalings)
SCALES = (2.0**1000, 2.0**-1060)
STEPS = 120
BITWISE = {_core.Preisach, _core.Cnia}  # core == reference to the bit (preisach.hpp, Decisions)
CNIA_TABLE_FIELD = "model.everett"  # the Cnia row's table is its model's


def _array_fields(row) -> list[str]:
    """The Config fields of ``row`` whose good value is a numeric array (1-D or more)."""
    names = []
    for name, value in row.good.items():
        if isinstance(value, (list, tuple, np.ndarray)):
            a = np.asarray(value)
            if a.ndim >= 1 and a.size and a.dtype.kind in "fiu":
                names.append(name)
    if row.core is _core.Cnia:
        names.append(CNIA_TABLE_FIELD)
    return names


CASES = [(row, name) for row in REGISTRY for name in _array_fields(row)]
# one row per core class and field (the registry's other shapes of a class repeat the same checks)
_seen: set = set()
CASES = [c for c in CASES if (c[0].core, c[1]) not in _seen and not _seen.add((c[0].core, c[1]))]


def _good_array(row, name) -> np.ndarray:
    value = CNIA_MODEL["everett"] if name == CNIA_TABLE_FIELD else row.good[name]
    return np.array(value, dtype=np.float64)


def _make(row, impl: str, name: str, table: np.ndarray):
    if name == CNIA_TABLE_FIELD:
        model = (_core.Preisach if impl == "core" else reference.Preisach)(**dict(CNIA_MODEL, everett=table))
        return (_core.Cnia if impl == "core" else reference.Cnia)(model, **row.good)
    return row.make(impl, **{name: table})


def _outcome(row, impl: str, name: str, table: np.ndarray):
    """("refused", the field the ValueError names) or ("accepted", the object)."""
    try:
        obj = _make(row, impl, name, table)
    except ValueError as exc:
        return "refused", str(exc).split(":", 1)[0]
    return "accepted", obj


def _outputs(row, obj, impl: str) -> np.ndarray:
    if row.inputs is None:
        run = row.run_plain if impl == "core" else row.run_plain_ref
        return np.asarray(run(obj, STEPS), dtype=np.float64)
    inp = row.inputs(testing.rng(7), STEPS)
    return np.array([out(obj.step(*row.args(inp, i))) for i in range(STEPS)])


def _same_outputs(row, a: np.ndarray, b: np.ndarray) -> bool:
    if row.core in BITWISE:
        return a.tobytes() == b.tobytes()
    if a.shape != b.shape or not np.array_equal(np.isfinite(a), np.isfinite(b)):
        return False
    fin = np.isfinite(a)
    if not np.array_equal(a[~fin], b[~fin], equal_nan=True):
        return False
    return rel_err(a[fin], b[fin]) <= 1e-12  # the registry's core == reference measure


def _check(row, name: str, table: np.ndarray, what: str) -> str:
    """Both refuse naming the same field, or both accept with the same outputs; returns the common outcome."""
    core = _outcome(row, "core", name, table)
    ref = _outcome(row, "reference", name, table)
    assert core[0] == ref[0], (row.id, name, what, core, ref)
    if core[0] == "refused":
        field = "everett" if name == CNIA_TABLE_FIELD else name
        assert core[1] == ref[1], (row.id, name, what, core[1], ref[1])
        assert core[1] in row.good or core[1] == field, (row.id, name, what, core[1])
        return "refused"
    a, b = _outputs(row, core[1], "core"), _outputs(row, ref[1], "reference")
    assert _same_outputs(row, a, b), (row.id, name, what, float(np.max(np.abs(a - b))))
    return "accepted"


def _positions(shape, gen, count: int) -> list[tuple]:
    """The first, last and middle entries, the diagonal's end and up to ``count`` random others."""
    size = int(np.prod(shape))
    flat = {0, size - 1, size // 2}
    flat.update(int(k) for k in gen.integers(0, size, count))
    if len(shape) == 2:
        flat.add(int(np.ravel_multi_index((shape[0] - 1, shape[1] - 1), shape)))
        flat.add(int(np.ravel_multi_index((shape[0] - 1, 0), shape)))
    return [np.unravel_index(k, shape) for k in sorted(flat)]


#: arrays up to this size get every position in the fast tier (the Preisach tables: 32 x 32); larger ones (the
#: 300 x 5 command table, whose core refusal takes 12 ms) their corners and ends and 40 random positions there,
#: every position in the slow tier
EVERY_POSITION = 1024
LARGE = [(r, n) for r, n in CASES if _good_array(r, n).size > EVERY_POSITION]


def _non_finite_everywhere(row, name, positions):
    good = _good_array(row, name)
    for pos in positions:
        for bad in NON_FINITE:
            t = good.copy()
            t[pos] = bad
            got = _check(row, name, t, f"{bad} at {pos}")
            # NaN is no value of any field; +-inf can be one ("no limit"), but never in a Preisach table
            if math.isnan(bad) or row.core in BITWISE:
                assert got == "refused", (row.id, name, pos, bad)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row,name", CASES, ids=[f"{r.id}-{n}" for r, n in CASES])
def test_non_finite_entries_in_every_position_are_treated_alike(row, name):
    shape = _good_array(row, name).shape
    if int(np.prod(shape)) <= EVERY_POSITION:
        positions = list(np.ndindex(shape))
    else:
        positions = _positions(shape, testing.rng(11), 40)
    _non_finite_everywhere(row, name, positions)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row,name", LARGE, ids=[f"{r.id}-{n}" for r, n in LARGE])
def test_non_finite_entries_in_every_position_of_large_arrays(row, name):
    _non_finite_everywhere(row, name, list(np.ndindex(_good_array(row, name).shape)))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row,name", CASES, ids=[f"{r.id}-{n}" for r, n in CASES])
def test_huge_subnormal_and_negative_zero_entries_agree(row, name):
    good = _good_array(row, name)
    gen = testing.rng(hash(name) % 2**32)
    outcomes = []
    for pos in _positions(good.shape, gen, 4):
        for v in FINITE:
            t = good.copy()
            t[pos] = v
            outcomes.append(_check(row, name, t, f"{v!r} at {pos}"))
    for s in SCALES:
        outcomes.append(_check(row, name, good * s, f"scaled by {s!r}"))
    t = good.copy()
    t[t == 0.0] = -0.0  # every zero negative
    outcomes.append(_check(row, name, t, "-0.0 for every zero"))
    assert outcomes.count("accepted") > 0  # the comparison of outputs ran at least once


def test_the_families_cover_the_tables_of_issue_20():
    covered = {(r.core, n) for r, n in CASES}
    for core, name in [(_core.Preisach, "everett"), (_core.Cnia, CNIA_TABLE_FIELD), (_core.CommandTable, "table"),
                       (_core.StateFeedback, "A"), (_core.StateFeedback, "L"), (_core.Smcpe, "B")]:
        assert (core, name) in covered
