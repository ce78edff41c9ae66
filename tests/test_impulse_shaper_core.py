"""flexctl._core.ImpulseShaper (C++) against flexctl.reference.ImpulseShaper (Jalili & Olgac 1998 eq. 7 directly).

Invalid configurations, fault semantics and determinism are contract tests (test_contract.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from contract import INF, NAN, SHAPE, VALUE, Row, example_values, scalar_poison
from hypothesis import given
from hypothesis import strategies as st

from flexctl import _core, reference, shaping
from flexctl import _testing as testing

IMPLS = [_core.ImpulseShaper, reference.ImpulseShaper]


def assert_close(a, b, rel=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(1.0, np.abs(b))
    err = np.max(np.abs(a - b) / scale) if a.size else 0.0
    assert err <= rel, f"max relative error {err:.3e} > {rel:.0e}"


@given(seed=st.integers(0, 2**32 - 1), rounding=st.sampled_from(["split", "nearest"]),
       dt=st.sampled_from([1e-3, 2.5e-4, 1.0 / 3000.0, 0.01]))
def test_cpp_equals_reference_random(seed, rounding, dt):
    gen = testing.rng(seed)
    shaper = testing.random_shaper(gen, dt=dt)
    x = testing.random_signal(gen, 1500)
    x0 = float(gen.normal())
    cpp = _core.ImpulseShaper(shaper, dt, rounding=rounding)
    ref = reference.ImpulseShaper(shaper, dt, rounding=rounding)
    cpp.reset(x0)
    ref.reset(x0)
    assert cpp.delay_samples == ref.delay_samples
    np.testing.assert_array_equal(cpp.taps[0], ref.taps[0])
    assert_close(cpp.taps[1], ref.taps[1])
    assert_close(cpp.run(x), ref.run(x))
    # single steps continue the same state
    assert_close([cpp.step(v) for v in x[:50]], [ref.step(v) for v in x[:50]])


def test_long_random_run_both_modes():
    gen = testing.rng()
    for rounding in ("split", "nearest"):
        shaper = shaping.convolve(shaping.zvd(2 * math.pi * 1.7, 0.03), shaping.ei(2 * math.pi * 5.3, 0.01))
        x = testing.random_signal(gen, 20000)
        cpp = _core.ImpulseShaper(shaper, 1e-3, rounding=rounding).run(x)
        ref = reference.ImpulseShaper(shaper, 1e-3, rounding=rounding).run(x)
        assert_close(cpp, ref)


def test_fault_holds_last_output_and_resumes():
    s = shaping.zv(5.0)
    x = np.sin(np.arange(300) * 0.05)
    bad = x.copy()
    bad[100], bad[101], bad[200] = np.nan, np.inf, -np.inf
    outs = []
    for impl in IMPLS:
        sh = impl(s, 1e-3)
        y = np.array([sh.step(v) for v in bad[:102]])
        assert sh.fault and sh.fault_count == 2
        assert y[100] == y[99] and y[101] == y[99]
        sh.step(0.0)
        assert not sh.fault
        y2 = sh.run(bad[102:])
        assert np.all(np.isfinite(y2))
        outs.append(np.concatenate([y, y2]))
    assert_close(outs[0], outs[1])


def test_capacity_real_use_and_too_long():
    slow = shaping.zvdd(2 * math.pi * 0.05)  # 30 s at 1 kHz
    sh = _core.ImpulseShaper(slow, 1e-3)
    assert sh.delay_samples == 30000
    y = sh.run(np.ones(31000))
    assert y[-1] == pytest.approx(1.0) and y[0] < 0.2
    for impl in IMPLS:
        with pytest.raises(ValueError, match="^times:"):
            impl(shaping.zvdd(2 * math.pi * 0.01), 1e-3)


def test_type_errors():
    with pytest.raises(TypeError):
        _core.ImpulseShaper(object(), 1e-3)
    with pytest.raises(TypeError):
        _core.ImpulseShaper("ab", [0.0, 1.0], 1e-3)


def test_positional_and_keyword_forms_agree():
    s = shaping.zvd(7.0)
    x = np.sin(np.arange(400) * 0.03)
    outs = []
    for impl in IMPLS:
        outs.append(impl(s, 1e-3, "nearest").run(x))
        outs.append(impl(shaper=s, dt=1e-3, rounding="nearest").run(x))
        outs.append(impl(s.amplitudes, s.times, 1e-3, "nearest").run(x))
        outs.append(impl(amplitudes=s.amplitudes, times=s.times, dt=1e-3, rounding="nearest").run(x))
    for o in outs[1:]:
        assert_close(o, outs[0])


@pytest.mark.parametrize("bad", [np.array([1 + 1j, 1.0]), np.array([True, True]), ["a", "b"], None])
def test_non_real_input_is_a_type_error(bad):
    with pytest.raises(TypeError, match="^amplitudes"):
        _core.ImpulseShaper(bad, [0.0, 0.1], 1e-3)
    with pytest.raises(TypeError, match="^dt"):
        _core.ImpulseShaper(shaping.zv(1.0), True)
    with pytest.raises(TypeError, match="^x"):
        _core.ImpulseShaper(shaping.zv(1.0), 1e-3).run(np.array([1 + 1j]))


# -- the contract rows (tests/contract.py's REGISTRY gives each every generic contract test) ---------------------------
SHAPER_GOOD = dict(amplitudes=[0.25, 0.5, 0.25], times=[0.0, 0.2503, 0.5006], dt=1e-3, rounding="split",
                   y_min=-3.0, y_max=3.0)


def shaper_inputs(gen, t):
    return 2.0 * testing.random_signal(gen, t)


SHAPER_INVALID = (
    ("dt", dict(dt=0.0), VALUE, "both"),
    ("dt", dict(dt=-1e-3), VALUE, "both"),
    ("dt", dict(dt=NAN), VALUE, "both"),
    ("dt", dict(dt=INF), VALUE, "both"),
    ("times", dict(dt=5e-324), VALUE, "both"),  # t / dt overflows
    ("amplitudes", dict(amplitudes=[], times=[]), SHAPE, "both"),
    ("amplitudes", dict(amplitudes=np.ones(129), times=np.zeros(129)), SHAPE, "both"),  # > 128 impulses
    ("amplitudes", dict(amplitudes=[1.0, NAN, 1.0]), VALUE, "both"),
    ("amplitudes", dict(amplitudes=[INF, 1.0, 1.0]), VALUE, "both"),
    ("amplitudes", dict(amplitudes=[1.0, -2.0, 1.0]), VALUE, "both"),  # zero sum
    ("amplitudes", dict(amplitudes=[1e308, 1e308, 1.0]), VALUE, "both"),  # the sum overflows
    ("times", dict(times=[0.0, -0.1, 0.2]), VALUE, "both"),
    ("times", dict(times=[0.2, 0.1, 0.3]), VALUE, "both"),  # descending
    ("times", dict(times=[0.0, NAN, 0.2]), VALUE, "both"),
    ("times", dict(times=[0.0, 0.1, INF]), VALUE, "both"),
    ("times", dict(times=[0.0, 0.1]), SHAPE, "both"),  # length mismatch
    ("times", dict(times=[0.0, 0.1, 100.0]), VALUE, "both"),  # 1e5 samples > 65535
    ("y_min", dict(y_min=1.0, y_max=0.0), VALUE, "both"),
    ("y_min", dict(y_min=0.5, y_max=0.5), VALUE, "both"),
    ("y_min", dict(y_min=NAN), VALUE, "both"),
    ("y_max", dict(y_max=NAN), VALUE, "both"),
    ("rounding", dict(rounding="floor"), SHAPE, "both"),
)

SHAPER = Row(
    id="impulse_shaper",
    core=_core.ImpulseShaper,
    reference=reference.ImpulseShaper,
    good=SHAPER_GOOD,
    invalid=SHAPER_INVALID,
    limits=lambda cfg: (cfg["y_min"], cfg["y_max"]),
    inputs=shaper_inputs,
    poison=scalar_poison,
    method_args={"step": (1.0,), "run": (np.ones(4),), "reset": (0.0,)},
)


ROWS = (SHAPER,)


def test_example_shows_what_it_says():
    """examples/01_impulse_shaper.py (mirrored by its C++ twin, tests/test_examples.py): a ZVD shaper's five taps, its unit DC gain and a step that settles at 1."""
    v = example_values("impulse_shaper")
    assert v["taps"] == [5]
    assert v["y"][-1] == 1.0
    assert abs(sum(v["amplitude"]) - 1) < 1e-12
