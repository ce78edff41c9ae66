"""flexctl.identify: modes from a time response and from a spectrum, and every refusal."""

from __future__ import annotations

import math
import re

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


# --- drift is fitted, never reported (issue 20) --------------------------------------------------------------

# drift the model holds exactly: offset, ramp, slow exponentials, oscillations of less than one period in 3 s
EXACT_DRIFT = {
    "ramp": 2.0 * T,
    "offset and ramp": 5.0 + 0.3 * T,
    "slow exponential": 2.0 * np.exp(-0.7 * T),
    "a third of a period": 0.8 * np.sin(2 * math.pi * T / 9.0),
    "three quarters of a period": 0.5 * np.sin(2 * math.pi * T / 4.0 + 1.0),
    "damped, 0.6 periods": 0.5 * np.exp(-0.3 * T) * np.cos(2 * math.pi * T / 5.0 + 1.0),
}
# drift it holds only approximately (by the slow terms)
POLYNOMIAL_DRIFT = {"quadratic": 0.5 * T**2 - T, "cubic": 0.1 * (T - 1.5) ** 3}


@pytest.mark.parametrize("drift", [*EXACT_DRIFT, *POLYNOMIAL_DRIFT])
def test_drift_alone_is_no_mode(drift):
    y = {**EXACT_DRIFT, **POLYNOMIAL_DRIFT}[drift]
    for record in (y, y + 0.01 * _testing.rng().standard_normal(T.size)):
        with pytest.raises(ValueError, match=r"^y: no lightly damped mode"):
            identify.modes(record, DT)


def test_the_issue_s_pure_ramp_is_no_mode():
    with pytest.raises(ValueError, match=r"^y: no lightly damped mode"):
        identify.modes(np.arange(2000) * 1e-3, 1e-3)


@pytest.mark.parametrize("drift", EXACT_DRIFT)
def test_drift_the_model_holds_leaves_the_modes_to_the_fit_tolerance(drift):
    # the same tolerances as the noise-free decay without drift: the drift is part of the model
    found = identify.modes(decay(T, TWO) + EXACT_DRIFT[drift], DT)
    assert len(found) == 2
    for m, (wn, zeta, amp, phase) in zip(found, TWO):
        assert m.wn == pytest.approx(wn, rel=1e-8)
        assert m.zeta == pytest.approx(zeta, rel=1e-6)
        assert m.amplitude == pytest.approx(amp, rel=1e-6)
        assert m.phase == pytest.approx(phase, abs=1e-6)
    assert found.nrmse < 1e-8


@pytest.mark.parametrize("drift", POLYNOMIAL_DRIFT)
def test_polynomial_drift_leaves_exactly_the_modes(drift):
    # not in the model: the slow terms take it up (what they miss stays in the residual, nrmse); the modes are
    # those of the record without drift within the noisy test's tolerances
    gen = _testing.rng()
    for noise in (0.0, 0.02):
        found = identify.modes(decay(T, TWO) + POLYNOMIAL_DRIFT[drift] + noise * gen.standard_normal(T.size), DT)
        assert len(found) == 2
        for m, (wn, zeta, amp, _) in zip(found, TWO):
            assert abs(m.wn - wn) / wn < 5e-3
            assert abs(m.zeta - zeta) < 0.2 * zeta
            assert abs(m.amplitude - amp) < 0.05 * amp
        if noise == 0.0:
            assert found.nrmse < 1e-6


def test_a_mode_completes_a_period_in_the_record():
    # 1.5 periods of a lightly damped 0.5 Hz mode in 3 s: a mode (next to the 5 Hz one); 0.9 periods: drift
    for f_slow, expected in ((0.5, 2), (0.3, 1)):
        modes = [TWO[0], (2 * math.pi * f_slow, 0.01, 0.7, 0.4)]
        found = identify.modes(decay(T, modes), DT)
        assert len(found) == expected
        for m in found:
            assert m.wd * (T.size - 1) * DT >= 2 * math.pi


# --- scale invariance: the record's units and dt's size (issue 20) -------------------------------------------

DBL_MAX = float(np.finfo(np.float64).max)
# a decay on an offset that keeps every sample away from zero (no sample of the scaled record is subnormal for
# the factors below), largest magnitude 1
UNIT = decay(T, TWO, offset=3.0)
UNIT = UNIT / np.max(np.abs(UNIT))


def same_modes(a, b, amplitude_exponent=0):
    """Bit for bit the same modes (amplitudes times 2**amplitude_exponent)."""
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert (x.wn, x.zeta, x.phase) == (y.wn, y.zeta, y.phase)
        assert x.amplitude == math.ldexp(y.amplitude, amplitude_exponent)


@pytest.mark.parametrize("exponent", [-1020, -997, -500, -1, 1, 511, 1000, 1023])
def test_a_power_of_two_scaling_gives_bit_identical_modes(exponent):
    # scaling by 2**k is exact in binary floating point, and so is the power of two modes() divides by: the
    # analysed record is the same bits, whatever k
    base = identify.modes(UNIT, DT)
    scaled = identify.modes(np.ldexp(UNIT, exponent), DT)
    same_modes(scaled, base, exponent)
    assert scaled.nrmse == base.nrmse and scaled.noise_rms == math.ldexp(base.noise_rms, exponent)
    assert np.array_equal(scaled.fitted, np.ldexp(base.fitted, exponent))


@pytest.mark.parametrize("factor", [1e-300, 3.3e-250, 1e-154, 1e-30, 0.37, 1e30, 1e154, 1e300, 1.7e308, DBL_MAX])
def test_any_scaling_gives_the_same_modes(factor):
    # fl(y c 2**e) = 2**e fl(y c) exactly (no sample leaves the normal range), c the factor's mantissa: the
    # modes are those of the record times c, bit for bit, amplitudes times 2**e; and the rounding of y c (half
    # an ulp a sample) moves the modes no more than the noise-free fit's tolerance
    mantissa, exponent = math.frexp(factor)
    scaled = UNIT * factor
    assert np.all(np.abs(scaled) >= np.finfo(np.float64).tiny)
    found = identify.modes(scaled, DT)
    same_modes(found, identify.modes(UNIT * mantissa, DT), exponent)
    peak = float(np.max(np.abs(decay(T, TWO, offset=3.0))))
    for m, (wn, zeta, amp, phase) in zip(found, TWO):
        assert m.wn == pytest.approx(wn, rel=1e-8)
        assert m.zeta == pytest.approx(zeta, rel=1e-6)
        assert m.amplitude / factor == pytest.approx(amp / peak, rel=1e-6)
        assert m.phase == pytest.approx(phase, abs=1e-6)


def test_the_issue_s_decay_scaled_by_1e154_has_its_modes():
    found = identify.modes(decay(T, TWO, offset=0.7) * 1e154, DT)
    assert len(found) == 2
    for m, (wn, zeta, amp, _) in zip(found, TWO):
        assert m.wn == pytest.approx(wn, rel=1e-8) and m.amplitude == pytest.approx(amp * 1e154, rel=1e-6)
    assert math.isfinite(found.noise_rms) and found.nrmse < 1e-8


@pytest.mark.parametrize("dt", [identify.DT_MIN, 1e-300, 2.0**-1000, 1e-3, 1.0, 1e300, DBL_MAX])
def test_the_sample_period_only_scales_the_frequencies(dt):
    # time is counted in samples: dt enters only as the last division wn = (rad/sample) / dt
    per_sample = identify.modes(UNIT, 1.0)
    found = identify.modes(UNIT, dt)
    assert len(found) == len(per_sample) == 2
    for m, p in zip(found, per_sample):
        assert m.wn == p.wn / dt and (m.zeta, m.amplitude, m.phase) == (p.zeta, p.amplitude, p.phase)


@pytest.mark.parametrize("dt", [5e-324, 1e-310, 1e-308, np.nextafter(identify.DT_MIN, 0.0)])
def test_a_sample_period_whose_nyquist_frequency_overflows_is_refused(dt):
    assert dt < identify.DT_MIN == math.pi / DBL_MAX
    for call in (lambda: identify.modes(UNIT, dt), lambda: identify.psd(UNIT, dt)):
        with pytest.raises(ValueError, match=r"^dt: must be at least pi / DBL_MAX"):
            call()


def test_the_issue_s_scipy_messages_are_named_now():
    with np.errstate(over="ignore"):
        overflowed = decay(T, TWO, offset=0.7) * 1.7e308  # the product overflows: the caller's inf
    with pytest.raises(ValueError, match=r"^y: must be finite \(sample 0 is inf\)"):
        identify.modes(overflowed, DT)
    found = identify.modes(decay(T, TWO, offset=0.7), 1e300)  # was scipy's "Each lower bound must be ..."
    assert [m.wn for m in found] == pytest.approx([wn / 1e300 for wn, _, _, _ in TWO], rel=1e-8)


@pytest.mark.parametrize("exponent", [-1000, -20, 20, 1000])
def test_psd_scales_exactly_with_a_power_of_two(exponent):
    f, p = identify.psd(UNIT, DT, nperseg=512)
    f2, p2 = identify.psd(np.ldexp(UNIT, exponent // 2), DT, nperseg=512)
    assert np.array_equal(f, f2) and np.array_equal(p2, np.ldexp(p, 2 * (exponent // 2)))


@pytest.mark.parametrize("factor, dt, match", [
    (1e200, DT, r"^y: its power spectral density .* exceeds the largest float"),
    (1e-200, DT, r"^y: its power spectral density .* below the smallest normal float"),
    (1.0, 1e-307, r"^y: its power spectral density .* below the smallest normal float"),
    (1.0, DBL_MAX, r"^dt: the spectrum's frequencies"),
])
def test_a_spectrum_out_of_the_float_range_is_refused(factor, dt, match):
    with pytest.raises(ValueError, match=match):
        identify.psd(UNIT * factor, dt)


@pytest.mark.parametrize("f_exponent, p_exponent", [(-1000, 0), (0, -1000), (1000, -1000), (-990, 1015)])
def test_modes_from_psd_is_bit_identical_under_power_of_two_scalings(f_exponent, p_exponent):
    p = spectrum(F, PEAKS)
    base = identify.modes_from_psd(F, p)
    found = identify.modes_from_psd(np.ldexp(F, f_exponent), np.ldexp(p, p_exponent))
    assert len(found) == len(base) == 2
    for m, b in zip(found, base):
        assert (m.wn, m.zeta, m.amplitude) == (math.ldexp(b.wn, f_exponent), b.zeta,
                                              math.ldexp(b.amplitude, p_exponent))
    assert found.nrmse == base.nrmse


@pytest.mark.parametrize("f_factor, p_factor", [(1e-300, 1.0), (1e300, 1e-300), (1.0, 1e305), (3e-7, 1e-290)])
def test_modes_from_psd_any_scaling_gives_the_same_modes(f_factor, p_factor):
    # the same tolerances as the exact spectrum unscaled (a half-ulp rounding of every bin is far below them)
    found = identify.modes_from_psd(F * f_factor, spectrum(F, PEAKS) * p_factor)
    assert len(found) == 2
    for m, (fn, zeta, height) in zip(found, PEAKS):
        assert m.f_hz / f_factor == pytest.approx(fn, rel=1e-5)
        assert m.zeta == pytest.approx(zeta, rel=1e-2)
        assert m.amplitude / p_factor == pytest.approx(height, rel=1e-2)


def test_a_spectrum_without_a_peak_is_refused_naming_psd():
    # was numpy's "zero-size array to reduction operation maximum which has no identity"
    with pytest.raises(ValueError, match=r"^psd: no resonance peak"):
        identify.modes_from_psd(F, np.linspace(1.0, 2.0, F.size))


# -- modes_from_psd names what is wrong with the pair before what psd alone would show (issue 20) -----------------

@pytest.mark.parametrize("n", [1, 10, identify.MIN_SAMPLES - 1, identify.MIN_SAMPLES, F.size - 1, F.size + 1])
@pytest.mark.parametrize("kind", ["spectrum", "constant"])
def test_a_psd_of_another_length_than_f_hz_is_refused_as_such(n, kind):
    """Whatever else is wrong with psd (too short, constant), a length other than f_hz's is the message."""
    f = np.linspace(0.0, 50.0, n) if kind == "constant" else F  # either side the wrong length
    p = np.ones(F.size) if kind == "constant" else spectrum(np.linspace(0.0, 50.0, n), PEAKS)
    with pytest.raises(ValueError, match=rf"^f_hz: expected {p.size} frequencies, one per psd value \(f_hz and "
                                         rf"psd differ in length\), got shape \({f.size},\)"):
        identify.modes_from_psd(f, p)


@pytest.mark.parametrize("n", [10, identify.MIN_SAMPLES, F.size])
@pytest.mark.parametrize("kind", ["all -1", "one bin", "-0 and -tiny"])
def test_negative_psd_values_are_refused_as_such(n, kind):
    """A negative bin is the message, also in a psd that is constant or too short as well."""
    f = np.linspace(0.0, 50.0, n)
    p = {"all -1": -np.ones(n), "one bin": np.where(np.arange(n) == n // 2, -2.0, spectrum(f, PEAKS)),
         "-0 and -tiny": np.where(np.arange(n) == n - 1, -5e-324, np.full(n, -0.0))}[kind]
    bad = int(np.flatnonzero(p < 0.0)[0])
    with pytest.raises(ValueError, match=rf"^psd: must be >= 0 \(a power spectral density; bin {bad} is "
                                         rf"{re.escape(repr(float(p[bad])))}\)"):
        identify.modes_from_psd(f, p)
