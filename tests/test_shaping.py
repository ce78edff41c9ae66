"""Shaper design: closed forms, Singh & Vadali (1993)'s ZV^n equivalence, residual vibration, bad input; and the
contract of the reference ImpulseShaper (storable bound, limits, field names)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize

from flexctl import shaping

ZETAS = [0.0, 0.02, 0.1, 0.2]


def test_zv_closed_form():
    wn, zeta = 3.0, 0.1
    s = shaping.zv(wn, zeta)
    big_k = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    np.testing.assert_allclose(s.amplitudes, [1 / (1 + big_k), big_k / (1 + big_k)], rtol=1e-15)
    np.testing.assert_allclose(s.times, [0.0, math.pi / (wn * math.sqrt(1 - zeta**2))], rtol=1e-15)
    assert s.duration == s.times[-1]


@pytest.mark.parametrize("n", range(1, 7))
@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.4])
def test_zv_n_is_convolution_of_n_zv(n, zeta):
    """Singh & Vadali (1993): a PPMD controller with n delays ((1 + K e^{-s dT})/(1 + K))^n is the (n+1)-impulse ZV^n."""
    direct = shaping.zv_n(2.5, zeta, n)
    conv = shaping.convolve(*[shaping.zv(2.5, zeta)] * n)
    assert len(direct) == len(conv) == n + 1
    np.testing.assert_allclose(conv.amplitudes, direct.amplitudes, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(conv.times, direct.times, rtol=1e-12, atol=1e-15)


def test_named_family_members():
    for n, f in ((1, shaping.zv), (2, shaping.zvd), (3, shaping.zvdd), (4, shaping.zvddd)):
        np.testing.assert_array_equal(f(1.3, 0.07).amplitudes, shaping.zv_n(1.3, 0.07, n).amplitudes)
    np.testing.assert_allclose(shaping.zvd(1.0).amplitudes, [0.25, 0.5, 0.25])


def test_mzv_undamped_values():
    s = shaping.mzv(2 * math.pi)  # 1 Hz: damped period 1 s
    np.testing.assert_allclose(s.amplitudes, [1 - 1 / math.sqrt(2), math.sqrt(2) - 1, 1 - 1 / math.sqrt(2)], rtol=1e-14)
    np.testing.assert_allclose(s.times, [0.0, 0.375, 0.75], rtol=1e-14)


@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("design", [shaping.zv, shaping.zvd, shaping.zvdd, shaping.zvddd, shaping.mzv])
def test_zero_vibration_at_design_frequency(design, zeta):
    s = design(4.0, zeta)
    assert shaping.residual_vibration(s, 4.0, zeta) < 1e-12
    # and not zero away from it (the check could fail)
    assert shaping.residual_vibration(s, 4.0 * 0.6, zeta) > 1e-3


@pytest.mark.parametrize("zeta", ZETAS)
# vtol 0.02 and 0.1 slow (12 root findings each); vtol 0.05 stays in the fast tier
@pytest.mark.parametrize("vtol", [pytest.param(0.02, marks=pytest.mark.slow), 0.05,
                                  pytest.param(0.1, marks=pytest.mark.slow)])
def test_ei_family_defining_properties(zeta, vtol):
    """Each hump of the residual curve rises exactly to vtol with zero slope; zeros between and beside."""
    wn = 2.0
    for design, humps in ((shaping.ei, 1), (shaping.ei2, 2), (shaping.ei3, 3)):
        s = design(wn, zeta, vtol)
        assert len(s) == humps + 2
        lo, hi = shaping.insensitivity(s, wn, zeta, level=vtol)
        hi = min(hi, 3.0)  # heavy damping: the band may not close above
        r = np.linspace(lo, hi, 20001)
        res = shaping.residual_vibration(s, r * wn, zeta)
        i = np.arange(1, r.size - 1)
        peaks = i[(res[i] > res[i - 1]) & (res[i] >= res[i + 1])]
        dips = i[(res[i] < res[i - 1]) & (res[i] <= res[i + 1])]
        assert len(peaks) == humps and len(dips) == humps + 1
        for p in peaks:
            top = optimize.minimize_scalar(lambda q: -shaping.residual_vibration(s, q * wn, zeta),
                                           bounds=(r[p - 1], r[p + 1]), method="bounded",
                                           options={"xatol": 1e-12})
            assert -top.fun == pytest.approx(vtol, rel=1e-7)
        for d in dips:
            assert res[d] < 1e-3 * vtol + 2e-4
        if humps % 2:
            assert shaping.residual_vibration(s, wn, zeta) == pytest.approx(vtol, rel=1e-9)
        else:
            assert shaping.residual_vibration(s, wn, zeta) < 1e-10


def test_ei_multi_hump_beyond_existence_names_zeta():
    assert len(shaping.ei(1.0, 0.5, 0.05)) == 3  # the one-hump design exists for heavy damping
    with pytest.raises(ValueError, match="^zeta:"):
        shaping.ei3(1.0, 0.3, 0.05)


def test_ei_undamped_closed_forms():
    """Singhose et al. (1994, 1997) closed forms for zeta = 0; impulses half a period apart."""
    v = 0.05
    period = 2 * math.pi / 3.0
    e1 = shaping.ei(3.0, 0.0, v)
    np.testing.assert_allclose(e1.amplitudes, [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4], rtol=1e-9)
    np.testing.assert_allclose(e1.times, [0, period / 2, period], rtol=1e-9)
    x = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1 / 3)
    a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
    np.testing.assert_allclose(shaping.ei2(3.0, 0.0, v).amplitudes, [a1, 0.5 - a1, 0.5 - a1, a1], rtol=1e-9)
    b1 = (1 + 3 * v + 2 * math.sqrt(2 * v * (v + 1))) / 16
    b2 = (1 - v) / 4
    np.testing.assert_allclose(shaping.ei3(3.0, 0.0, v).amplitudes, [b1, b2, 1 - 2 * (b1 + b2), b2, b1], rtol=1e-9)
    np.testing.assert_allclose(shaping.ei3(3.0, 0.0, v).times, np.arange(5) * period / 2, rtol=1e-9)


def test_robustness_ranking_and_durations():
    wn = 1.0
    width = {n: np.subtract(*shaping.insensitivity(f(wn), wn)[::-1])
             for n, f in (("zv", shaping.zv), ("mzv", shaping.mzv), ("zvd", shaping.zvd), ("zvdd", shaping.zvdd),
                          ("ei", shaping.ei), ("ei2", shaping.ei2), ("ei3", shaping.ei3))}
    assert width["zv"] < width["mzv"] < width["zvd"] < width["ei"] < width["ei2"] < width["ei3"]
    assert width["zvd"] < width["zvdd"]
    # 5 % insensitivity of ZV is about +/-3.8 % (the classic 0.075 total width is at 5 %? derive: |cos(pi r / 2)| = 0.05)
    r_hi = 2 / math.pi * math.acos(-0.05)
    assert shaping.insensitivity(shaping.zv(wn), wn)[1] == pytest.approx(r_hi, rel=1e-9)
    d = {n: f(wn).duration for n, f in (("zv", shaping.zv), ("mzv", shaping.mzv), ("zvd", shaping.zvd),
                                        ("zvdd", shaping.zvdd))}
    assert d["zv"] < d["mzv"] < d["zvd"] < d["zvdd"]
    assert d["mzv"] == pytest.approx(0.75 * 2 * math.pi / wn)


def test_residual_vibration_vectorised_and_unshaped_is_one():
    s = shaping.zvd(2.0, 0.1)
    w = np.linspace(0.5, 5, 12).reshape(3, 4)
    out = shaping.residual_vibration(s, w, 0.1)
    assert out.shape == (3, 4)
    np.testing.assert_allclose(out.ravel(), [shaping.residual_vibration(s, x, 0.1) for x in w.ravel()])
    np.testing.assert_allclose(shaping.residual_vibration(shaping.custom([1], [0]), w, 0.3), 1.0)


def test_convolve_several_modes_cancels_each():
    s = shaping.convolve(shaping.zv(1.0, 0.01), shaping.zvd(3.7, 0.05), shaping.ei(9.0, 0.0))
    assert len(s) == 2 * 3 * 3
    assert shaping.residual_vibration(s, 1.0, 0.01) < 1e-12
    assert shaping.residual_vibration(s, 3.7, 0.05) < 1e-12
    assert shaping.residual_vibration(s, 9.0, 0.0) <= 0.05 + 1e-12
    assert s.duration == pytest.approx(sum(x.duration for x in (shaping.zv(1.0, 0.01), shaping.zvd(3.7, 0.05),
                                                                 shaping.ei(9.0, 0.0))))


@given(st.lists(st.floats(0.01, 10.0), min_size=1, max_size=12), st.data())
def test_shaper_invariants(amps, data):
    gaps = data.draw(st.lists(st.floats(0.0, 2.0), min_size=len(amps), max_size=len(amps)))
    times = np.cumsum(gaps)
    s = shaping.custom(amps, times)
    assert s.amplitudes.sum() == pytest.approx(1.0, rel=1e-12)
    assert s.times[0] == 0.0
    assert np.all(np.diff(s.times) > 0)  # merged: strictly ascending
    assert s.amplitudes.dtype == np.float64 and s.times.dtype == np.float64
    with pytest.raises(ValueError):
        s.amplitudes[0] = 1.0


def test_coincident_impulses_merged():
    s = shaping.custom([1, 1, 2], [0.0, 0.5, 0.5])
    np.testing.assert_allclose(s.amplitudes, [0.25, 0.75])
    np.testing.assert_allclose(s.times, [0.0, 0.5])


BAD = [
    (lambda: shaping.zv(0.0), "wn"),
    (lambda: shaping.zv(-1.0), "wn"),
    (lambda: shaping.zv(float("nan")), "wn"),
    (lambda: shaping.zvd(1.0, 1.0), "zeta"),
    (lambda: shaping.zvdd(1.0, -0.1), "zeta"),
    (lambda: shaping.mzv(1.0, float("inf")), "zeta"),
    (lambda: shaping.ei(1.0, 0.0, 0.0), "vtol"),
    (lambda: shaping.ei2(1.0, 0.0, 1.0), "vtol"),
    (lambda: shaping.ei3(1.0, 0.0, float("nan")), "vtol"),
    (lambda: shaping.zv_n(1.0, 0.0, 0), "n"),
    (lambda: shaping.custom([1, 1], [0.0, -1.0]), "times"),
    (lambda: shaping.custom([1, 1], [1.0, 0.5]), "times"),
    (lambda: shaping.custom([1, -1], [0.0, 1.0]), "amplitudes"),
    (lambda: shaping.custom([1, float("nan")], [0.0, 1.0]), "amplitudes"),
    (lambda: shaping.custom([1, 2], [0.0]), "times"),
    (lambda: shaping.custom([], []), "amplitudes"),
    (lambda: shaping.residual_vibration(shaping.zv(1.0), 0.0), "wn"),
    (lambda: shaping.insensitivity(shaping.zv(1.0), 1.0, level=1.5), "level"),
    (lambda: shaping.convolve(), "shapers"),
]


@pytest.mark.parametrize("call,param", BAD)
def test_bad_input_names_parameter(call, param):
    with pytest.raises(ValueError, match=rf"^{param}:"):
        call()


def test_type_errors():
    with pytest.raises(TypeError, match="n"):
        shaping.zv_n(1.0, 0.0, 2.5)
    with pytest.raises(TypeError, match="wn"):
        shaping.zv("fast")


@settings(max_examples=25)
@given(zeta=st.floats(0.0, 0.95), vtol=st.floats(1e-6, 0.99), humps=st.sampled_from([1, 2, 3]))
def test_ei_either_meets_its_definition_or_names_the_parameter(zeta, vtol, humps):
    design = {1: shaping.ei, 2: shaping.ei2, 3: shaping.ei3}[humps]
    try:
        s = design(1.5, zeta, vtol)
    except ValueError as exc:
        assert str(exc).startswith(("zeta:", "vtol:"))
        return
    at_wn = float(shaping.residual_vibration(s, 1.5, zeta))
    if humps % 2:
        assert at_wn == pytest.approx(vtol, rel=1e-7)
    else:
        assert at_wn < 1e-9
    assert np.all(s.amplitudes > 0) and s.amplitudes.sum() == pytest.approx(1.0)


# -- the reference ImpulseShaper's configuration contract and storable bound -------------------------------------
from flexctl.reference import ImpulseShaper as RefShaper  # noqa: E402

SHAPER_GOOD = dict(amplitudes=[1.0, 1.0], times=[0.0, 0.1], dt=1e-3)


@pytest.mark.parametrize("name", ["y_min", "y_max"])
@pytest.mark.parametrize("junk", [None, "abc", True])
def test_reference_shaper_limits_must_be_real_numbers(name, junk):
    with pytest.raises(TypeError, match="^" + name):
        RefShaper(**dict(SHAPER_GOOD, **{name: junk}))


@pytest.mark.parametrize("name,value", [("y_min", -math.inf), ("y_min", math.nan), ("y_max", math.inf),
                                        ("y_max", math.nan)])
def test_reference_shaper_infinite_limits_are_refused_naming_the_field(name, value):
    with pytest.raises(ValueError, match="^" + name + ":") as exc:
        RefShaper(**dict(SHAPER_GOOD, **{name: value}))
    assert (exc.value.field, exc.value.status) == (name, "NotFinite")


def test_reference_shaper_widest_finite_limits_are_fine():
    s = RefShaper(**dict(SHAPER_GOOD, y_min=-sys.float_info.max, y_max=sys.float_info.max))
    assert s.step(1.0) == 0.5 and s.config["y_min"] == -sys.float_info.max
    assert RefShaper(**SHAPER_GOOD).config["y_max"] == sys.float_info.max  # the default: no limit


def test_reference_shaper_storable_bound():
    s = RefShaper(**SHAPER_GOOD)
    x_bound = 2.0**1022  # S = sum |w| = 1 = 0.5 * 2^1 -> X = 2^(1023 - 1)
    assert s.input_bound == x_bound
    assert s.step(x_bound) == 0.5 * x_bound and not s.fault
    held = s.step(np.nextafter(x_bound, math.inf))  # finite but not storable: a fault
    assert held == 0.5 * x_bound and s.fault and s.fault_count == 1
    # the last accepted input was stored in its place: the delayed tap later reads x_bound, no overflow
    ys = s.run(np.full(200, -x_bound))
    assert np.all(np.isfinite(ys)) and not s.fault
    # cancelling weights: S = 3 (1.5 = 0.75 * 2^2) -> X = 2^1021
    c = RefShaper([2.0, -1.0], [0.0, 0.1], 1e-3)
    assert c.input_bound == 2.0**1021
    c.step(2.0**1021)
    assert not c.fault
    c.step(1.5 * 2.0**1021)
    assert c.fault


def test_reference_shaper_reset_with_unstorable_x0():
    s = RefShaper(**SHAPER_GOOD)
    s.reset(1e308)
    assert s.fault and s.fault_count == 1
    assert s.step(0.0) == 0.0 and not s.fault  # the history is 0
    s.reset(math.nan)
    assert s.fault
    s.reset(2.0)
    assert not s.fault and s.step(2.0) == 2.0


def test_reference_shaper_fault_count_saturates():
    s = RefShaper(**SHAPER_GOOD)
    s.fault_count = 2**32 - 2
    s.step(math.nan)
    s.step(math.inf)
    assert s.fault_count == 2**32 - 1


# -- every designer over the whole finite frequency range (issue 20) --------------------------------------------

_DBL_MAX = float(np.finfo(np.float64).max)
_EPS = float(np.finfo(np.float64).eps)
#: from the smallest subnormal to the largest float, and the two frequencies of the issue (3.2e10 merged into a
#: pass-through by the absolute 1e-10 s tolerance; 1e-300 worked)
with np.errstate(over="ignore"):  # geomspace's last power overflows before it is set to the end point
    WIDE_WN = sorted({*np.geomspace(5e-324, _DBL_MAX, 13).tolist(), 3.2e10, 1e-300, 2.2250738585072014e-308,
                      _DBL_MAX})
assert all(math.isfinite(w) and w > 0 for w in WIDE_WN)
DESIGNERS = {
    "zv": shaping.zv, "zvd": shaping.zvd, "zvdd": shaping.zvdd, "zvddd": shaping.zvddd,
    "zv^6": lambda wn, zeta: shaping.zv_n(wn, zeta, 6), "mzv": shaping.mzv,
    "ei": lambda wn, zeta: shaping.ei(wn, zeta, 0.05), "ei2": lambda wn, zeta: shaping.ei2(wn, zeta, 0.05),
    "ei3": lambda wn, zeta: shaping.ei3(wn, zeta, 0.05),
}


@pytest.mark.parametrize("zeta", [0.0, 0.05])
@pytest.mark.parametrize("kind", list(DESIGNERS))
def test_every_designer_keeps_its_residual_at_every_frequency(kind, zeta):
    """A design at ``wn`` is the design at 1 rad/s with its times divided by ``wn`` (the residual depends on
    ``w t`` only), so its residual vibration at its own frequency is the designer's (0 for the ZV family and ZV^n,
    MZV and EI2; ``vtol`` for EI and EI3) at every ``wn``, or ``wn`` is refused by name because the design's times
    overflow. Bound on the difference: each of the ``n`` terms ``A_i exp(zeta w (t_i - t_n)) cos/sin(w_d t_i)``
    has its phase ``w_d t_i`` (at most ``phi = w_d t_n``) from a few roundings (``t_i / wn`` or ``i pi / w_d``,
    ``w_d = wn sqrt(1 - zeta^2)``, the product: 4 ulps, and as much again for a subnormal ``t_i`` near the
    bottom of the range, whose spacing 2^-1074 is at most 2 ulps of the ones here), so the sum moves by at most
    ``8 eps phi`` plus the ``2 n eps`` of the sum and the amplitudes: 16 eps (n + phi) covers it."""
    design = DESIGNERS[kind]
    unit = design(1.0, zeta)
    want = float(shaping.residual_vibration(unit, 1.0, zeta))
    phi = math.sqrt(1.0 - zeta * zeta) * unit.duration
    bound = 16 * _EPS * (len(unit) + phi)
    for wn in WIDE_WN:
        try:
            s = design(wn, zeta)
        except ValueError as exc:
            assert str(exc).startswith("wn:"), (wn, str(exc))
            assert unit.duration / 2 > wn * _DBL_MAX / 4, f"{kind}({wn!r}) refused although its times fit"
            continue
        assert len(s) == len(unit), (wn, s)
        got = float(shaping.residual_vibration(s, wn, zeta))
        assert abs(got - want) <= bound, (wn, got, want)
        np.testing.assert_allclose(s.amplitudes, unit.amplitudes, rtol=4 * _EPS, atol=0.0)


def test_zv_at_3_2e10_rad_s_is_two_impulses():
    s = shaping.zv(3.2e10)
    assert len(s) == 2 and float(shaping.residual_vibration(s, 3.2e10)) < 1e-15


def test_convolving_a_fast_mode_with_a_slow_one_keeps_both():
    # merging is relative to the product's duration: a mode 1e8 times faster still has its impulses apart
    s = shaping.convolve(shaping.zv(1.0), shaping.zv(1e8))
    assert len(s) == 4
    assert shaping.residual_vibration(s, 1.0) < 1e-12 and shaping.residual_vibration(s, 1e8) < 1e-7


# -- custom amplitudes and insensitivity over the whole finite range (issue 20) ---------------------------------


def _no_warning(f, *args):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow warning is no way to refuse (or to accept)
        return f(*args)


@pytest.mark.parametrize("k", sorted({*range(-1074, 1023, 37), 1021, 1022}))
def test_custom_amplitudes_in_any_power_of_two_units_give_the_same_shaper(k):
    """Normalising ``a 2^k`` (exact, every ``a_i 2^k`` an integer times a power of two within the range) gives
    bit for bit the shaper of ``a``: also when the sum overflows (k >= 1021 here), with no warning."""
    a = np.array([1.0, 2.0, 3.0])
    want = shaping.custom(a, [0.0, 0.1, 0.2])
    got = _no_warning(shaping.custom, np.ldexp(a, k), [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(got.amplitudes, want.amplitudes)
    np.testing.assert_array_equal(got.times, want.times)


@pytest.mark.parametrize("amplitudes, want", [([1e308, 1e308], [0.5, 0.5]), ([-1.7e308, -1.7e308], [0.5, 0.5]),
                                              ([1e308, 1e308, -1e308], [1.0, 1.0, -1.0])])
def test_custom_amplitudes_whose_sum_overflows_are_normalised(amplitudes, want):
    got = _no_warning(shaping.custom, amplitudes, [0.0, 1.0, 2.0][: len(amplitudes)])
    np.testing.assert_array_equal(got.amplitudes, want)


def test_custom_amplitudes_summing_to_zero_are_refused_without_a_warning():
    with pytest.raises(ValueError, match="^amplitudes: must sum to a finite non-zero value"):
        _no_warning(shaping.custom, [1e308, -1e308], [0.0, 1.0])


@pytest.mark.parametrize("zeta", [0.0, 0.05])
@pytest.mark.parametrize("kind", list(DESIGNERS))
def test_insensitivity_is_the_same_band_at_every_frequency(kind, zeta):
    """The band is in ratios of ``wn`` and the residual depends on ``w t`` only: every design that exists at ``wn``
    has the band of its design at 1 rad/s, also at ``wn`` near the largest float (where ``r wn`` for the scan's
    r <= 10 overflows). Bound: the residual moves by at most ``b = 16 eps (n + 10 phi)`` (as in
    test_every_designer_keeps_its_residual_at_every_frequency, phases up to 10 times larger), so an edge moves by
    at most ``b / |dV/dr|`` there, plus brentq's ``xtol`` (1e-12) and 4 eps relative on each of the two runs."""
    design = DESIGNERS[kind]
    unit = design(1.0, zeta)
    want = shaping.insensitivity(unit, 1.0, zeta)
    phi = math.sqrt(1.0 - zeta * zeta) * unit.duration
    b = 16 * _EPS * (len(unit) + 10 * phi)
    h = 1e-6
    slopes = [abs(float(np.diff(shaping.residual_vibration(unit, [r - h, r + h], zeta))[0])) / (2 * h) for r in want]
    tols = [2 * (1e-12 + 4 * _EPS * r) + 2 * b / s for r, s in zip(want, slopes)]
    for wn in WIDE_WN:
        try:
            s = design(wn, zeta)
        except ValueError:
            continue  # times that overflow (test_every_designer_keeps_its_residual_at_every_frequency)
        got = _no_warning(shaping.insensitivity, s, wn, zeta)
        for g, w, tol in zip(got, want, tols):
            assert abs(g - w) <= tol, (wn, got, want)


@pytest.mark.parametrize("level", [1e-12, 0.05, 0.5, 0.999])
def test_insensitivity_of_a_shaper_above_level_at_wn_is_nan(level):
    """No band contains 1 when the residual at ``wn`` exceeds ``level``: ``(nan, nan)``, the documented value
    (flexctl.plot.residual_vibration labels such a shaper '> level at wn'). A pass-through leaves 1 everywhere."""
    passthrough = shaping.custom([1.0], [0.0])
    for wn in (1e-300, 10.0, _DBL_MAX):
        assert float(shaping.residual_vibration(passthrough, wn)) == 1.0
        lo, hi = _no_warning(shaping.insensitivity, passthrough, wn, 0.0, level)
        assert math.isnan(lo) and math.isnan(hi)
    with pytest.raises(TypeError, match="^shaper: expected a Shaper"):
        shaping.insensitivity([1.0], 10.0)
