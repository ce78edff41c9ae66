"""flexctl.reference.ImpulseShaper (Jalili & Olgac 1998 eq. 7 directly) against hand-computed taps and outputs:
the split and nearest roundings of a delay between samples, the normalised amplitudes, the capacity of 65535
samples to the sample. Each closed form is checked on the core too (IMPLS), with the same numbers."""

from __future__ import annotations

import numpy as np
import pytest

from flexctl import _core, reference, shaping

IMPLS = [_core.ImpulseShaper, reference.ImpulseShaper]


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
