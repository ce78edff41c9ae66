"""flexctl.identify: modes from a time response and from a spectrum, and every refusal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from flexctl import _testing, identify

DT = 1e-3


def decay(t, modes, offset=0.0):
    """sum of A exp(-zeta wn t) cos(wd t + phase) + offset."""
    y = np.full_like(t, offset)
    for wn, zeta, amp, phase in modes:
        wd = wn * math.sqrt(1 - zeta * zeta)
        y += amp * np.exp(-zeta * wn * t) * np.cos(wd * t + phase)
    return y


T = np.arange(3000) * DT
TWO = [(2 * math.pi * 5.0, 0.02, 1.0, 0.3), (2 * math.pi * 13.0, 0.01, 0.4, -1.0)]


def test_noise_free_free_decay_is_recovered_to_the_fit_tolerance():
    found = identify.modes(decay(T, TWO, offset=0.7), DT)
    assert len(found) == 2
    for m, (wn, zeta, amp, phase) in zip(found, TWO):  # strongest first
        assert m.wn == pytest.approx(wn, rel=1e-8)
        assert m.zeta == pytest.approx(zeta, rel=1e-6)
        assert m.amplitude == pytest.approx(amp, rel=1e-6)
        assert m.phase == pytest.approx(phase, abs=1e-6)
        assert m.f_hz == pytest.approx(wn / (2 * math.pi))
        assert m.wd == pytest.approx(wn * math.sqrt(1 - zeta**2))
    assert found.nrmse < 1e-8
    assert found.fitted.shape == T.shape


def test_noisy_step_response_modes_within_half_a_percent():
    gen = _testing.rng()
    y = 1.0 - decay(T, [(w, z, a, 0.0) for w, z, a, _ in TWO]) + 0.02 * gen.standard_normal(T.size)
    found = identify.modes(y, DT)
    assert len(found) == 2
    for m, (wn, zeta, amp, _) in zip(found, TWO):
        assert abs(m.wn - wn) / wn < 5e-3
        assert abs(m.zeta - zeta) < 0.2 * zeta
        assert abs(m.amplitude - amp) < 0.05 * amp
    # the residual is the noise: rms 0.02
    assert found.noise_rms == pytest.approx(0.02, rel=0.1)


def test_n_modes_returns_the_strongest():
    found = identify.modes(decay(T, TWO), DT, n_modes=1)
    assert len(found) == 1 and found[0].wn == pytest.approx(TWO[0][0], rel=1e-6)


def test_more_modes_asked_than_present_is_refused():
    with pytest.raises(ValueError, match=r"^n_modes: asked for 3 modes"):
        identify.modes(decay(T, TWO), DT, n_modes=3)


def test_pure_noise_has_no_mode():
    with pytest.raises(ValueError, match=r"^y: no lightly damped mode"):
        identify.modes(_testing.rng().standard_normal(2000), DT)


@pytest.mark.parametrize("y, match", [
    (np.ones(10), r"^y: too short, 10 samples"),
    (np.zeros(identify.MIN_SAMPLES - 1), r"^y: too short"),
    (np.full(500, 3.0), r"^y: is constant"),
    (np.concatenate((np.sin(np.arange(100.0)), [np.nan])), r"^y: must be finite \(sample 100 is nan\)"),
    (np.concatenate(([np.inf], np.sin(np.arange(100.0)))), r"^y: must be finite \(sample 0 is inf\)"),
    (np.ones((40, 2)), r"^y: expected a 1-D array"),
])
def test_bad_records_are_refused_naming_y(y, match):
    with pytest.raises(ValueError, match=match):
        identify.modes(y, DT)


@pytest.mark.parametrize("y", ["abc", None, [True] * 50, np.ones(50, dtype=complex)])
def test_non_numbers_are_type_errors_naming_y(y):
    with pytest.raises(TypeError, match=r"^y: "):
        identify.modes(y, DT)


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, math.inf])
def test_bad_dt_is_refused(dt):
    with pytest.raises(ValueError, match=r"^dt: "):
        identify.modes(decay(T, TWO), dt)


@pytest.mark.parametrize("n, exc", [(0, ValueError), (1.5, TypeError), (True, TypeError)])
def test_bad_n_modes_is_refused(n, exc):
    with pytest.raises(exc, match=r"^n_modes: "):
        identify.modes(decay(T, TWO), DT, n_modes=n)


# --- spectra ---------------------------------------------------------------------------------------

F = np.linspace(0.0, 50.0, 2001)


def spectrum(f, modes, floor=1e-3):
    p = np.full_like(f, floor)
    for fn, zeta, height in modes:
        r = f / fn
        p += height * (2 * zeta) ** 2 / ((1 - r * r) ** 2 + (2 * zeta * r) ** 2)
    return p


PEAKS = [(7.0, 0.03, 5.0), (21.0, 0.015, 1.0)]


@pytest.mark.parametrize("floor", [0.0, 1e-3])
def test_exact_resonance_spectrum_is_recovered(floor):
    # each peak is fitted where it dominates: the other peak's tail and the floor bias it a little
    found = identify.modes_from_psd(F, spectrum(F, PEAKS, floor=floor))
    assert len(found) == 2
    for m, (fn, zeta, height) in zip(found, PEAKS):
        assert m.f_hz == pytest.approx(fn, rel=1e-5)
        assert m.zeta == pytest.approx(zeta, rel=1e-2)
        assert m.amplitude == pytest.approx(height, rel=1e-2)


def test_welch_spectrum_of_a_noise_driven_machine_within_one_percent():
    gen = _testing.rng()
    u = gen.standard_normal(400_000)
    acc = 0.01 * gen.standard_normal(u.size)  # a displacement sensor: peaks 1 / (2 zeta)^2 above DC
    for fn, zeta, _ in PEAKS:
        wn = 2 * math.pi * fn
        num, den, _ = signal.cont2discrete(([wn * wn], [1, 2 * zeta * wn, wn * wn]), DT, method="zoh")
        acc += signal.lfilter(num.ravel(), den, u)
    f, p = identify.psd(acc, DT, nperseg=4096)
    found = identify.modes_from_psd(f, p)
    got = sorted(m.f_hz for m in found)
    assert len(got) == 2
    for g, (fn, zeta, _) in zip(got, PEAKS):
        assert abs(g - fn) / fn < 1e-2


@pytest.mark.parametrize("f, p, match", [
    (F[:-1], spectrum(F, PEAKS), r"^f_hz: expected 2001 frequencies"),
    (F[::-1], spectrum(F, PEAKS), r"^f_hz: must be >= 0 and strictly ascending"),
    (F - 1.0, spectrum(F, PEAKS), r"^f_hz: must be >= 0"),
    (np.where(F == F[5], np.nan, F), spectrum(F, PEAKS), r"^f_hz: must be finite"),
    (F, -spectrum(F, PEAKS), r"^psd: must be >= 0"),
    (F, np.where(F == F[9], np.inf, spectrum(F, PEAKS)), r"^psd: must be finite \(sample 9 is inf\)"),
    (F, np.full(F.size, 2.0), r"^psd: is constant"),
    (F[:20], spectrum(F[:20], PEAKS), r"^psd: too short"),
    (F, 1.0 + 0.01 * np.sin(F), r"^psd: no resonance peak"),
])
def test_bad_spectra_are_refused(f, p, match):
    with pytest.raises(ValueError, match=match):
        identify.modes_from_psd(f, p)


def test_more_peaks_asked_than_present_is_refused():
    with pytest.raises(ValueError, match=r"^n_modes: asked for 3 modes, the spectrum shows 2"):
        identify.modes_from_psd(F, spectrum(F, PEAKS), n_modes=3)


def test_slow_mode_in_a_finely_sampled_record():
    # 10 kHz for 6 s: a 4 Hz mode spans 2500 samples a period, far more than a Hankel matrix's rows; the coarse
    # (block-mean) pass finds it, the fine one the 48 Hz mode
    dt = 1e-4
    t = np.arange(60_000) * dt
    modes = [(25.0, 0.02, 0.6, 0.0), (300.0, 0.01, 0.4, 0.0)]
    y = 1.0 - decay(t, modes) + 0.01 * _testing.rng().standard_normal(t.size)
    found = identify.modes(y, dt)
    assert len(found) == 2
    for m, (wn, zeta, amp, _) in zip(found, modes):
        assert abs(m.wn - wn) / wn < 1e-3 and abs(m.zeta - zeta) < 0.1 * zeta


def test_psd_helper_is_welch_and_refuses_bad_segments():
    from scipy import signal as sg

    y = decay(T, TWO)
    f, p = identify.psd(y, DT, nperseg=512)
    f2, p2 = sg.welch(y, fs=1 / DT, nperseg=512, detrend="constant")
    assert np.array_equal(f, f2) and np.array_equal(p, p2)
    with pytest.raises(ValueError, match=r"^nperseg: must be >= 8"):
        identify.psd(y, DT, nperseg=4)
    with pytest.raises(TypeError, match=r"^nperseg: "):
        identify.psd(y, DT, nperseg=100.5)
    with pytest.raises(ValueError, match=r"^y: is constant"):
        identify.psd(np.zeros(100), DT)


@pytest.mark.parametrize("case", range(5))
def test_random_noise_free_single_modes_are_recovered(case):
    gen = _testing.rng(_testing.SEED + case)
    wn, zeta = gen.uniform(8.0, 400.0), 10 ** gen.uniform(-3, -1)
    amp, phase, offset = gen.uniform(0.1, 10.0), gen.uniform(-3.0, 3.0), gen.uniform(-5.0, 5.0)
    found = identify.modes(decay(T, [(wn, zeta, amp, phase)], offset), DT)
    assert len(found) == 1
    m = found[0]
    assert m.wn == pytest.approx(wn, rel=1e-7)
    assert m.zeta == pytest.approx(zeta, rel=1e-5)
    assert m.amplitude == pytest.approx(amp, rel=1e-6)
    assert math.remainder(m.phase - phase, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
