"""flexctl._core.ImpulseShaper (C++) against flexctl.reference.ImpulseShaper (Jalili & Olgac 1998 eq. 7 directly).

Invalid configurations, fault semantics and determinism are contract tests (test_contract.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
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


def test_split_and_nearest_differ_only_by_interpolation():
    s = shaping.custom([0.5, 0.5], [0.0, 0.10025])
    for impl in IMPLS:
        split = impl(s, 1e-3).run(np.ones(200))
        near = impl(s, 1e-3, rounding="nearest").run(np.ones(200))
        assert split[100] == pytest.approx(0.875, rel=1e-12)
        assert near[100] == 1.0
        np.testing.assert_allclose(split[:100], 0.5)
        np.testing.assert_allclose(split[101:], 1.0, rtol=1e-14)


def test_amplitudes_and_times_form_and_normalisation():
    for impl in IMPLS:
        a = impl([2.0, 2.0], [0.0, 0.5], 1e-3)  # whole-sample delay: one tap each
        d, w = a.taps
        np.testing.assert_array_equal(d, [0, 500])
        np.testing.assert_allclose(w, [0.5, 0.5])
        assert a.delay_samples == 500


def test_reset_fills_history():
    s = shaping.zvd(3.0)
    for impl in IMPLS:
        sh = impl(s, 1e-3)
        sh.reset(2.5)
        np.testing.assert_allclose(sh.run(np.full(10, 2.5)), 2.5)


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


def test_capacity_boundary_is_exact():
    dt = 1e-3
    for impl in IMPLS:
        ok = impl([1.0, 1.0], [0.0, 65535 * dt], dt)
        assert ok.delay_samples == 65535
        with pytest.raises(ValueError, match="^times"):
            impl([1.0, 1.0], [0.0, 65535.5 * dt], dt)  # split: needs sample 65536
        with pytest.raises(ValueError, match="^times"):
            impl([1.0, 1.0], [0.0, 65536 * dt], dt)


def test_long_fractional_delay_is_split_not_snapped():
    """30000.2 samples: split 0.8 / 0.2 (a tolerance coarser than two ulps would round it to 30000)."""
    for impl in IMPLS:
        d, w = impl([1.0, 1.0], [0.0, 30.0002], 1e-3).taps
        np.testing.assert_array_equal(d, [0, 30000, 30001])
        np.testing.assert_allclose(w, [0.5, 0.4, 0.1], rtol=1e-9)
