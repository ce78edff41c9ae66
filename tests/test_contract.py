"""Generic contract tests: every row of the registry (tests/contract.py) gets all of them.

* invalid configurations raise ValueError naming the Config field, in the core and in the reference, and
  ``validate()`` reports the same field; the statuses they produce cover every ``_core.Status``;
* ``configure()`` with a bad configuration keeps the old one in force;
* outputs are finite and inside the limits on every step, faulted ones included; a step with a non-finite
  input holds the previous output and sets ``fault``; a step whose inputs are all moderate is never a fault,
  whatever came before (NaN/Inf bursts, huge finite values up to the largest double), over >= 1e5 steps;
* core == reference to 1e-12 relative over long random runs with faults;
* bitwise determinism (two instances, and one instance after ``reset()``);
* no method or property crashes on an object whose ``__init__`` was never called;
* no heap in the C++ step path (the C++ test binary's generic no-heap test covers each core class).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from contract import REGISTRY, SHAPE, VALUE, WITH_INPUTS, WITHOUT_INPUTS, long_run_params, out, rel_err, traj_reference
from hypothesis import given, settings
from hypothesis import strategies as st

from flexctl import _core
from flexctl import _testing as testing
from flexctl._contract import ConfigError

MODERATE = 1e150  # |v| <= MODERATE is a moderate input: it must never fault, whatever the history


def ids(rows):
    return [r.id for r in rows]


def invalid_cases():
    for row in REGISTRY:
        for i, (fld, over, kind, which) in enumerate(row.invalid):
            for impl in ("core", "reference") if which == "both" else ("core",):
                yield pytest.param(row, fld, over, impl, id=f"{row.id}-{impl}-{fld}-{i}")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the reference forming 1e308 + 1e308 on its way to rejecting
@pytest.mark.parametrize("row,fld,over,impl", list(invalid_cases()))
def test_invalid_configuration_names_its_field(row, fld, over, impl):
    with pytest.raises(ValueError, match=rf"^{fld}:"):
        row.make(impl, **over)


def value_cases():
    for row in REGISTRY:
        for i, (fld, over, kind, _) in enumerate(row.invalid):
            if kind == VALUE:
                yield pytest.param(row, fld, over, id=f"{row.id}-{fld}-{i}")


@pytest.mark.parametrize("row,fld,over", list(value_cases()))
def test_validate_reports_the_field_without_raising(row, fld, over):
    cfg = row.core.Config(**dict(row.good, **over))
    res = row.core.validate(cfg)
    assert not res and res.status != _core.Status.Ok
    assert res.field == fld
    good = row.core.validate(row.core.Config(**row.good))
    assert good and good.status == _core.Status.Ok


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row,fld,over", [p for p in value_cases() if p.values[0].invalid[int(p.id.rsplit("-", 1)[1])][3] == "both"])
def test_reference_rejects_with_the_same_status(row, fld, over):
    """Core and reference agree on the reason too, not only on the field."""
    core = row.core.validate(row.core.Config(**dict(row.good, **over)))
    with pytest.raises(ValueError) as exc:
        row.make("reference", **over)
    assert (exc.value.field, exc.value.status) == (core.field, core.status.name), str(exc.value)


# -- one contract: a non-finite entry is NotFinite, an inverted pair is NotOrdered on its min side --------------------
# Derived from each row's good configuration, so a new row (or a new Config field) is covered without a case list.
POISONS = (math.nan, math.inf, -math.inf)


def real_entries(good: dict):
    """(field, position) for every real field of a good configuration: a float scalar (position None), or the entry
    position classes of a float array: its first and last entry and, for a matrix or table, the other two corners
    (above and below the diagonal). Integers, strings, None (an option not given) and empty arrays are not real
    fields."""
    for name, value in good.items():
        if value is None or isinstance(value, (bool, int, str)):
            continue
        if isinstance(value, float):
            yield name, None
            continue
        a = np.asarray(value)
        if a.dtype.kind != "f" or a.size == 0:
            continue
        corners = {(0,) * a.ndim, tuple(d - 1 for d in a.shape)}
        if a.ndim == 2:
            corners |= {(0, a.shape[1] - 1), (a.shape[0] - 1, 0)}
        yield from ((name, pos) for pos in sorted(corners))


def with_value(good: dict, name: str, pos, value: float) -> dict:
    """The override that sets entry pos of field name (the whole field for pos None) to value."""
    if pos is None:
        return {name: value}
    a = np.array(good[name], dtype=float)
    a[pos] = value
    return {name: a}


def limit_pairs(good: dict):
    """Every (x_min, x_max) pair of fields of a configuration."""
    return [(lo, lo[:-4] + "_max") for lo in good if lo.endswith("_min") and lo[:-4] + "_max" in good]


def rejected_by(row, over: dict) -> tuple:
    """(core validate()'s (status, field), the core constructor's message, the reference's ConfigError)."""
    res = row.core.validate(row.core.Config(**dict(row.good, **over)))
    with pytest.raises(ValueError) as core:
        row.make("core", **over)
    with pytest.raises(ConfigError) as ref:
        row.make("reference", **over)
    return (res.status.name, res.field), str(core.value), (ref.value.status, ref.value.field)


def not_finite_cases():
    for row in REGISTRY:
        for name, pos in real_entries(row.good):
            for v in POISONS:
                at = "" if pos is None else "[" + ",".join(map(str, pos)) + "]"
                yield pytest.param(row, name, pos, v, id=f"{row.id}-{name}{at}-{v}")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row,name,pos,value", list(not_finite_cases()))
def test_a_non_finite_entry_is_not_finite_naming_its_field(row, name, pos, value):
    """NaN, +inf or -inf in any real field (a scalar, or an entry of a vector, matrix or table): NotFinite naming
    that field, in the core's validate() and constructor and in the reference, for every registry row."""
    core, message, ref = rejected_by(row, with_value(row.good, name, pos, value))
    assert core == ("NotFinite", name)
    assert message.startswith(f"{name}:"), message
    assert ref == ("NotFinite", name)


def not_ordered_cases():
    for row in REGISTRY:
        for lo, hi in limit_pairs(row.good):
            low, high = np.asarray(row.good[lo], dtype=float), np.asarray(row.good[hi], dtype=float)
            cases = {"equal": {lo: high}, "inverted": {lo: high, hi: low}}
            if high.ndim:  # one axis of a per-axis pair
                one = low.copy()
                one[-1] = high[-1]
                cases["equal_last_axis"] = {lo: one}
            for kind, over in cases.items():
                over = {k: (float(x) if np.ndim(x) == 0 else x) for k, x in over.items()}
                yield pytest.param(row, lo, over, id=f"{row.id}-{lo}-{kind}")


def test_every_limits_pair_is_covered():
    """The pairs the not-ordered test derives: every controller with output or input limits has one."""
    assert {r.id.split("_")[0] for r in REGISTRY if limit_pairs(r.good)} >= {"impulse", "smcpe", "mirror", "preisach",
                                                                                "repetitive", "state"}


@pytest.mark.parametrize("row,lo,over", list(not_ordered_cases()))
def test_an_inverted_or_equal_pair_blames_its_min_side(row, lo, over):
    """min == max or min > max, whatever the pair (u_min/u_max, y_min/y_max): NotOrdered naming the min side, in
    the core and in the reference."""
    core, message, ref = rejected_by(row, over)
    assert core == ("NotOrdered", lo)
    assert message.startswith(f"{lo}:"), message
    assert ref == ("NotOrdered", lo)


# Arguments numpy would read as numbers but the binding refuses (bool, bytes-like, complex, None), and a Python int
# beyond int64 that is still a finite float64: core and reference follow the same rules for every Config field.
ODD_ARGUMENTS = (None, True, "1", b"\x01", bytearray(b"\x01\x02\x03"), memoryview(b"\x01\x02\x03"), 1 + 0j, 2**64,
                 -(2**70), 10**400)


def _outcome(make):
    try:
        make()
    except (TypeError, ValueError, OverflowError) as exc:
        return "TypeError" if isinstance(exc, TypeError) else "ValueError"
    return "accepted"


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row", REGISTRY, ids=ids(REGISTRY))
def test_core_and_reference_treat_odd_argument_types_alike(row):
    for name in row.good:
        for odd in ODD_ARGUMENTS:
            if odd is None and row.reference is traj_reference and name == "dt":
                continue  # the twin samples in seconds: dt=None is its documented "no sample period"
            core, ref = (_outcome(lambda impl=impl: row.make(impl, **{name: odd})) for impl in ("core", "reference"))
            assert core == ref, (name, odd, core, ref)


def test_invalid_tables_produce_every_status():
    """Derived from _core.Status itself: a new code without a registry case that produces it fails here."""
    seen = set()
    for row in REGISTRY:
        for fld, over, kind, _ in row.invalid:
            if kind == VALUE:
                seen.add(row.core.validate(row.core.Config(**dict(row.good, **over))).status)
    every = set(_core.Status.__members__.values())
    assert every - seen == {_core.Status.Ok}


def keyword_defaults(cls) -> dict[str, str]:
    """parameter -> its default as the constructor's signature shows it, over every overload of ``__init__``."""
    out = {}
    for line in (cls.__init__.__doc__ or "").splitlines():
        if "__init__(self" in line:
            out.update(re.findall(r"(\w+): object = ([^,)]+)", line))
    return out


def defaults_cases():
    for row in REGISTRY:
        if row.factory is None:
            for name in keyword_defaults(row.core):
                if name in row.good and hasattr(row.core.Config(), name):
                    yield pytest.param(row, name, id=f"{row.id}-{name}")


@pytest.mark.parametrize("row,name", list(defaults_cases()))
def test_an_omitted_keyword_is_the_configs_default(row, name):
    """A keyword left out of the constructor takes the core Config's own default (never a second copy of it)."""
    kw = {k: v for k, v in row.good.items() if k != name}
    got, want = getattr(row.core(**kw).config, name), getattr(row.core.Config(), name)
    assert np.array_equal(np.asarray(got), np.broadcast_to(want, np.shape(got))), (name, got, want)  # per axis


def test_the_defaults_cases_cover_every_class_with_defaults():
    covered = {p.values[0].core for p in defaults_cases()}
    assert covered == {r.core for r in REGISTRY if r.factory is None and keyword_defaults(r.core).keys() & r.good.keys()}
    assert _core.MirrorDescentIsm in covered and _core.StateFeedback in covered and _core.RepetitiveLearningSmc in covered


@pytest.mark.parametrize("row", [r for r in REGISTRY if r.invalid], ids=ids([r for r in REGISTRY if r.invalid]))
def test_configure_keeps_the_old_configuration(row):
    a, b = row.make("core"), row.make("core")
    before = a.config
    for fld, over, kind, _ in row.invalid:
        if kind != VALUE:
            continue
        with pytest.raises(ValueError, match=rf"^{fld}:"):
            a.configure(row.core.Config(**dict(row.good, **over)))
    after = a.config
    for name in row.good:
        np.testing.assert_array_equal(np.asarray(getattr(after, name), dtype=object),
                                      np.asarray(getattr(before, name), dtype=object), err_msg=name)
    # and it still behaves exactly like an instance that never saw the bad configurations
    assert outputs(row, a, 500, seed=3).tobytes() == outputs(row, b, 500, seed=3).tobytes()
    # retuning in place works: configure() with the config read back is accepted and resets
    a.configure(a.config)
    assert outputs(row, a, 200, seed=4).tobytes() == outputs(row, row.make("core"), 200, seed=4).tobytes()


def outputs(row, obj, t, seed):
    if row.inputs is None:
        return np.asarray(row.run_plain(obj, t))
    inp = row.inputs(testing.rng(seed), t)
    return np.array([out(obj.step(*row.args(inp, i))) for i in range(t)])


# -- fault semantics -------------------------------------------------------------------------------------------------
def poisoned(row, gen, t, p_bad, p_huge):
    """Moderate inputs with non-finite values on some steps (random and in bursts) and huge finite values on others."""
    inp = row.inputs(gen, t)
    bad = gen.random(t) < p_bad
    for start in gen.integers(0, t, size=3):
        bad[start:start + int(gen.integers(1, 40))] = True
    bad[[0, 5, 6, 7, 50, 51]] = True
    huge = (gen.random(t) < p_huge) & ~bad
    for i in np.flatnonzero(bad):
        for _ in range(int(gen.integers(1, 4))):
            row.poison(gen, inp, i, float(gen.choice([np.nan, np.inf, -np.inf])))
    for i in np.flatnonzero(huge):
        row.poison(gen, inp, i, float(gen.choice([-1.0, 1.0]) * 10.0 ** gen.uniform(150.5, math.log10(1.7e308))))
    return inp, bad, huge


def check_fault_semantics(row, obj, inp, bad, huge, t):
    """Step t samples, checking every one; returns the outputs and the fault flags."""
    lo, hi = row.limits(row.good)
    ys, flags = [], []
    faults = 0
    for i in range(t):
        y = out(obj.step(*row.args(inp, i)))
        assert np.all(np.isfinite(y)), i
        assert np.all((y >= lo) & (y <= hi)), (i, y)
        f = bool(obj.fault)
        faults += f
        assert obj.fault_count == faults
        if bad[i]:
            assert f, f"non-finite input not flagged at step {i}"
        if not bad[i] and not huge[i]:
            assert not f, f"moderate input faulted at step {i}"
        if f and ys:
            np.testing.assert_array_equal(y, ys[-1])
        ys.append(y)
        flags.append(f)
    return np.array(ys), np.array(flags)


@settings(max_examples=12)
@given(seed=st.integers(0, 2**32 - 1), p_bad=st.sampled_from([0.002, 0.05, 0.3]),
       p_huge=st.sampled_from([0.0, 0.01, 0.2]))
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row", long_run_params(WITH_INPUTS))  # a class's other shapes: slow
def test_fault_semantics(row, seed, p_bad, p_huge):
    """12 examples x 10_000 steps per row through the core's batch run() (>= 1e5 steps), every property
    checked step by step on the first 500 through step() in the core and in the reference."""
    t, n_step = 10_000, 500
    gen = testing.rng(seed)
    inp, bad, huge = poisoned(row, gen, t, p_bad, p_huge)
    lo, hi = row.limits(row.good)
    core = row.make("core")
    batch = np.asarray(core.run(*row.batch(inp))).reshape(t, -1)
    assert np.all(np.isfinite(batch)) and np.all((batch >= lo) & (batch <= hi))
    held = np.all(batch[1:] == batch[:-1], axis=1)
    assert np.all(held[bad[1:]]), "a non-finite input did not hold the output"
    extra = core.fault_count - int(bad.sum())  # faults besides the non-finite steps: only huge ones may
    assert 0 <= extra <= int(huge.sum())
    ys, flags = check_fault_semantics(row, row.make("core"), inp, bad, huge, n_step)
    np.testing.assert_array_equal(ys.reshape(n_step, -1), batch[:n_step])  # run() is the same state machine
    ys_ref, flags_ref = check_fault_semantics(row, row.make("reference"), inp, bad, huge, n_step)
    np.testing.assert_array_equal(flags_ref, flags)  # the same fault decisions on every finite input
    assert rel_err(ys_ref, ys) <= 1e-12


def replay(row, obj, inp, t):
    return np.array([out(obj.step(*row.args(inp, i))) for i in range(t)])


@settings(max_examples=15)
@given(seed=st.integers(0, 2**32 - 1), at=st.integers(0, 150), exp=st.floats(200.0, math.log10(1.7976e308)),
       sign=st.sampled_from([-1.0, 1.0]))
@pytest.mark.parametrize("row", long_run_params(WITH_INPUTS))  # a class's other shapes: slow
def test_one_huge_value_never_makes_a_moderate_input_fault(row, seed, at, exp, sign):
    t = 400
    gen = testing.rng(seed)
    inp = row.inputs(gen, t)
    row.poison(gen, inp, at, sign * 10.0 ** exp)
    for impl in ("core", "reference"):
        obj = row.make(impl)
        for i in range(t):
            y = out(obj.step(*row.args(inp, i)))
            assert np.all(np.isfinite(y))
            if i != at:
                assert not obj.fault, (impl, i)


# -- core == reference, determinism ----------------------------------------------------------------------------------
@settings(max_examples=4)
@given(seed=st.integers(0, 2**32 - 1))
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("row", long_run_params(WITH_INPUTS))  # a class's other shapes: slow
def test_core_equals_reference(row, seed):
    t = 3000
    gen = testing.rng(seed)
    inp, bad, huge = poisoned(row, gen, t, 0.002, 0.002)
    core, ref = row.make("core"), row.make("reference")
    a = np.asarray(core.run(*row.batch(inp))).reshape(t, -1)
    b = replay(row, ref, inp, t).reshape(t, -1)
    assert rel_err(a, b) <= 1e-12
    assert core.fault_count == ref.fault_count


@pytest.mark.parametrize("row", WITHOUT_INPUTS, ids=ids(WITHOUT_INPUTS))
def test_core_equals_reference_without_inputs(row):
    core, ref = row.make("core"), row.make("reference")
    t = int(math.ceil(core.duration / row.good["dt"])) + 50
    assert rel_err(row.run_plain(core, t), row.run_plain_ref(ref, t)) <= 1e-12


@pytest.mark.parametrize("row", REGISTRY, ids=ids(REGISTRY))
def test_bitwise_determinism(row):
    a, b = row.make("core"), row.make("core")
    first = outputs(row, a, 5000, seed=9)
    assert first.tobytes() == outputs(row, b, 5000, seed=9).tobytes()
    a.reset()
    assert outputs(row, a, 5000, seed=9).tobytes() == first.tobytes()


@pytest.mark.parametrize("row", WITHOUT_INPUTS, ids=ids(WITHOUT_INPUTS))
def test_outputs_inside_limits_without_inputs(row):
    core = row.make("core")
    lo, hi = row.limits(row.good)
    pos = row.run_plain(core, int(math.ceil(core.duration / row.good["dt"])) + 10)[:, 0]
    assert np.all(np.isfinite(pos)) and np.all((pos >= lo) & (pos <= hi))


# -- safe before __init__ --------------------------------------------------------------------------------------------
CLASSES = sorted({r.core for r in REGISTRY}, key=lambda c: c.__name__)


def _before_init(names: list[str]) -> subprocess.CompletedProcess:
    """contract.check_before_init of each class in ``names``, in one fresh interpreter; prints "checked NAME COUNT"."""
    here = Path(__file__).resolve().parent
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(here), os.environ.get("PYTHONPATH", "")]))
    code = (f"import contract\nfor n in {names!r}:\n"
            "    print('checked', n, contract.check_before_init(n), flush=True)")
    return subprocess.run([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=120 * len(names), env=env)


@pytest.fixture(scope="module")
def before_init_counts() -> dict[str, int]:
    """Every class checked in one subprocess (starting one costs a second: the imports), trusted only if it exited
    cleanly; after any failure or crash the dict is empty and each test checks its class in a process of its own."""
    proc = _before_init([c.__name__ for c in CLASSES])
    if proc.returncode != 0:
        return {}
    return {w[1]: int(w[2]) for w in (line.split() for line in proc.stdout.splitlines()) if w[:1] == ["checked"]}


@pytest.mark.parametrize("cls", CLASSES, ids=[c.__name__ for c in CLASSES])
def test_every_member_is_safe_before_init(cls, before_init_counts):
    """In a subprocess: a crash (the old segfault) fails this test instead of killing the session."""
    if cls.__name__ not in before_init_counts:  # the shared process failed: this class alone, as its own witness
        proc = _before_init([cls.__name__])
        assert proc.returncode == 0, proc.stdout[-3000:]
        before_init_counts = {cls.__name__: int(proc.stdout.split()[-1])}
    assert before_init_counts[cls.__name__] >= 5  # members checked


# -- no heap (C++) ---------------------------------------------------------------------------------------------------
@pytest.mark.slow  # the C++ test binary (cpp_build)
def test_no_heap_covers_every_core_class(cpp_test_run):
    proc = cpp_test_run
    assert proc.returncode == 0, proc.stdout[-4000:]
    for cls in CLASSES:
        assert f"no_heap {cls.__name__}: 0 allocations" in proc.stdout, proc.stdout[-4000:]
    assert "[ ok ] no_heap" in proc.stdout and " allocations" not in proc.stdout.replace(": 0 allocations", "")
