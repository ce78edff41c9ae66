"""flexctl.shaping.recommend: the ranking rule, the residuals it reports, and every refusal."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from flexctl import _shapers, identify, recommend as rec, shaping

DT = 1e-3
WN = 2 * math.pi * 5.0


def worst(s, wn, zeta, band, dt=DT):
    """Worst residual over wn (1 +/- band) of s as the runtime shaper realises it, on a fine grid."""
    grid = wn * np.linspace(1 - band, 1 + band, 2001)
    return float(np.max(shaping.residual_vibration(rec.realised(s, dt), grid, zeta)))


@pytest.mark.slow  # two fresh interpreters importing flexctl in either order
def test_reexported_from_shaping_and_importable_first():
    assert shaping.recommend is rec.recommend
    for first in ("flexctl.recommend", "flexctl.shaping"):
        out = subprocess.run([sys.executable, "-c", f"import {first}; import flexctl.shaping as s; s.recommend"],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr


def test_without_uncertainty_zv_is_suggested():
    ranking = shaping.recommend(identify.Mode(WN, 0.0, 1.0), DT, band=0.0)
    assert ranking.best.name == "zv"
    assert ranking.best.residual < 1e-3  # the split delay of the runtime shaper
    assert ranking.best.duration == pytest.approx(math.pi / WN, rel=1e-9)


def test_ranking_rule_and_reported_residuals():
    zeta = 0.02
    ranking = shaping.recommend([identify.Mode(WN, zeta, 1.0)], DT, band=0.1)
    assert sorted(r.name for r in ranking) == sorted(rec.KINDS)
    for r in ranking:
        assert r.duration == r.shaper.duration
        # reported on a 201-point grid, checked on a 10x finer one
        assert r.residual == pytest.approx(worst(r.shaper, WN, zeta, 0.1), rel=1e-3, abs=1e-5)
        assert r.spectrum_residual is None
    good = [r for r in ranking if r.residual <= ranking.target * (1 + 1e-6)]
    rest = ranking[len(good):]
    assert ranking[:len(good)] == good and good
    assert [r.duration for r in good] == sorted(r.duration for r in good)
    assert [r.residual for r in rest] == sorted(r.residual for r in rest)
    assert all(r.residual > ranking.target for r in rest)
    assert ranking.best is ranking[0] and ranking.best.residual <= 0.05
    assert ranking.table().splitlines()[-1].startswith(f"suggested shaper: {ranking.best.name} ")


@pytest.mark.parametrize("kind", rec.KINDS)
def test_tuning_the_design_frequency_never_loses(kind):
    zeta = 0.05
    ranking = shaping.recommend(identify.Mode(WN, zeta, 1.0), DT, band=0.15)
    tuned = next(r for r in ranking if r.name == kind)
    nominal = getattr(shaping, kind)(WN, zeta, *((0.05,) if kind.startswith("ei") else ()))
    assert tuned.residual <= worst(nominal, WN, zeta, 0.15) + 1e-9


def test_max_duration_leaves_out_longer_designs():
    full = shaping.recommend(identify.Mode(WN, 0.01, 1.0), DT)
    limit = sorted(r.duration for r in full)[2] * (1 + 1e-9)
    short = shaping.recommend(identify.Mode(WN, 0.01, 1.0), DT, max_duration=limit)
    assert len(short) == 3 and all(r.duration <= limit for r in short)
    with pytest.raises(ValueError, match=r"^max_duration: no design is as short as"):
        shaping.recommend(identify.Mode(WN, 0.01, 1.0), DT, max_duration=1e-3)


def test_two_modes_every_combination_and_both_bands_met():
    modes = [identify.Mode(WN, 0.02, 1.0), identify.Mode(2.7 * WN, 0.01, 0.3)]
    ranking = shaping.recommend(modes, DT, band=0.1)
    assert len(ranking) == len(rec.KINDS) ** 2
    assert all(r.name.count("*") == 1 for r in ranking)
    best = ranking.best
    assert best.residual <= 0.05
    for m in modes:
        assert worst(best.shaper, m.wn, m.zeta, 0.1) <= 0.05 * (1 + 1e-3)
    assert ranking.modes == [(m.wn, m.zeta) for m in modes]


def test_from_a_spectrum():
    f = np.linspace(0.0, 40.0, 1601)
    r = f / 5.0
    p = 1e-3 + (2 * 0.02) ** 2 / ((1 - r * r) ** 2 + (2 * 0.02 * r) ** 2)
    ranking = shaping.recommend((f, p), DT)
    assert ranking.modes[0][0] == pytest.approx(WN, rel=1e-4)
    zeta = ranking.modes[0][1]
    excess = np.clip(p[1:] - np.median(p[1:]), 0.0, None)
    for e in ranking:
        v = shaping.residual_vibration(rec.realised(e.shaper, DT), 2 * np.pi * f[1:], zeta)
        assert e.spectrum_residual == pytest.approx(math.sqrt(np.sum(excess * v**2) / np.sum(excess)), rel=1e-12)
    # what is left is mostly the resonance's tail below 3 Hz, which no shaper (unit DC gain) removes
    assert ranking.best.spectrum_residual < 0.15


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(modes=[]), ValueError, r"^modes: at least one mode"),
    (dict(modes="zv"), TypeError, r"^modes: expected a Mode"),
    (dict(modes=[identify.Mode(WN, 1.0, 1.0)]), ValueError, r"^modes: mode 0: zeta"),
    (dict(modes=[identify.Mode(-WN, 0.0, 1.0)]), ValueError, r"^modes: mode 0: wn"),
    (dict(dt=0.0), ValueError, r"^dt: "),
    (dict(dt=0.2), ValueError, r"^dt: the mode at 5 Hz \(\+10 %\) lies above the Nyquist frequency"),
    (dict(band=-0.1), ValueError, r"^band: must lie in \[0, 0.5\)"),
    (dict(band=0.5), ValueError, r"^band: "),
    (dict(band=math.nan), ValueError, r"^band: must be finite"),
    (dict(band="wide"), TypeError, r"^band: "),
    (dict(target=0.0), ValueError, r"^target: "),
    (dict(target=1.0), ValueError, r"^target: "),
    (dict(max_duration=-1.0), ValueError, r"^max_duration: "),
    (dict(modes=(np.linspace(0, 1, 5), np.ones(5))), ValueError, r"^psd: "),
])
def test_bad_arguments_are_refused(kwargs, exc, match):
    args = dict(modes=identify.Mode(WN, 0.0, 1.0), dt=DT)
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        shaping.recommend(args.pop("modes"), **args)


def test_suggestion_does_not_flip_with_small_damping_changes():
    # an EI's worst case over the band is flat in its design frequency: the nominal-nearest choice keeps the
    # ranking's head from depending on which point of the plateau an optimiser lands on
    base = [(2 * math.pi * 4.0, 0.02), (2 * math.pi * 11.0, 0.01)]
    names = set()
    for factor in (0.99, 1.0, 1.01):
        ranking = shaping.recommend([identify.Mode(w, z * factor, 1.0) for w, z in base], DT)
        names.add(ranking.best.name)
    assert len(names) == 1, names


def test_designs_the_runtime_cannot_hold_are_left_out():
    # 0.08 Hz at 10 kHz: ZV needs 62 832 samples of delay, MZV 94 248 (the runtime holds 65 535)
    ranking = shaping.recommend(identify.Mode(0.5, 0.0, 1.0), 1e-4, band=0.0)
    assert [r.name for r in ranking] == ["zv"]
    with pytest.raises(ValueError, match=r"^dt: no design fits flexctl.ImpulseShaper at dt = 1e-05 s"):
        shaping.recommend(identify.Mode(0.5, 0.0, 1.0), 1e-5)
    # four modes, one design each: EI3^4 has 625 impulses, more than 128
    four = [identify.Mode(WN * k, 0.01, 1.0) for k in (1.0, 2.3, 3.7, 5.1)]
    names = [r.name for r in shaping.recommend(four, DT)]
    assert "ei3*ei3*ei3*ei3" not in names and "zv*zv*zv*zv" in names


# -- the impulse count of a candidate is followed while it is built (issue 20) ----------------------------------


from flexctl.reference.impulse_shaper import MAX_IMPULSES  # noqa: E402  (the runtime's capacity, 128)


class _MergeCount:
    """Wraps _shapers._merge (every partial product and every Shaper passes through it) and records the size of each
    train it is given; fails at once on one larger than ``bound`` (the code before the fix convolved every
    candidate in full: 2^12 impulses for ZV on 12 modes, 5^12 for EI3)."""

    def __init__(self, monkeypatch, bound: int):
        self.bound, self.sizes, self._merge = bound, [], _shapers._merge
        monkeypatch.setattr(_shapers, "_merge", self)

    def __call__(self, a, t, *args):
        self.sizes.append(int(np.size(t)))
        assert np.size(t) <= self.bound, f"a train of {np.size(t)} impulses was built (bound {self.bound})"
        return self._merge(a, t, *args)


def _work_bound(n_modes: int) -> tuple[int, int]:
    """(largest train, total impulses merged) that recommend's candidate builds may reach for n_modes > 3, from
    the algorithm: a partial product is merged to at most MAX_IMPULSES before the next factor (at most 5 impulses,
    EI3) multiplies it, so no train exceeds 128 x 5; each of the 6 kinds is one candidate, built by n (n + 1) / 2
    coarse steps and n exact ones. The tuning's own trains (one factor each, 41 grid points and at most 500
    bounded-search evaluations per factor, one factor per (mode, kind)) are added."""
    largest = MAX_IMPULSES * 5
    steps = len(rec.KINDS) * (n_modes * (n_modes + 1) // 2 + n_modes)
    tuning = len(rec.KINDS) * n_modes * (41 + 500) * 5
    return largest, steps * largest + tuning


def test_twelve_modes_that_fit_are_built_in_bounded_work(monkeypatch):
    # modes at W / k: ZV's half periods are k h, so the 2^12 sums fall on the 79 multiples 0..78 of h (band 0
    # keeps the factors at their nominal frequencies); EI3's 5^12 fall on too many for 128
    modes = [identify.Mode(2 * math.pi * 20.0 / k, 0.02, 1.0) for k in range(1, 13)]
    largest, total = _work_bound(len(modes))
    count = _MergeCount(monkeypatch, largest)
    ranking = shaping.recommend(modes, DT, band=0.0)
    assert sum(count.sizes) <= total
    assert [r.name for r in ranking] == ["*".join(["zv"] * 12)]
    best = ranking.best.shaper
    assert len(best) == 79
    for m in modes:  # the design is the convolution of the 12 ZVs: it cancels each mode
        assert shaping.residual_vibration(best, m.wn, m.zeta) < 1e-9


def test_twelve_distinct_modes_are_refused_for_their_impulse_count(monkeypatch):
    modes = [identify.Mode(WN * (1 + 0.37 * k), 0.01 + 0.002 * k, 1.0) for k in range(12)]
    largest, total = _work_bound(len(modes))
    count = _MergeCount(monkeypatch, largest)
    with pytest.raises(ValueError, match=r"^modes: no design for these 12 modes fits flexctl.ImpulseShaper's 128 "
                                         r"impulses: .*\(the furthest, zv\*zv\*.*, exceeds 128 after 8 of its 12 "):
        shaping.recommend(modes, DT)
    assert sum(count.sizes) <= total


def test_the_refusal_names_the_impulse_count_not_the_sample_period():
    # eight modes: 2^8 > 128 for the smallest design (before the fix: "dt: ... use a longer sample period")
    modes = [identify.Mode(WN * (1 + 0.37 * k), 0.01, 1.0) for k in range(8)]
    with pytest.raises(ValueError, match=r"^modes: no design for these 8 modes fits flexctl.ImpulseShaper's 128 "
                                         "impulses") as info:
        shaping.recommend(modes, DT)
    assert "sample period" not in str(info.value)


@pytest.mark.parametrize("n_modes", [4, 6, 7])
def test_a_candidate_is_left_out_exactly_when_its_convolution_has_more_than_128_impulses(n_modes):
    # the early stop is a lower bound of the exact count: what it leaves out really has more than 128 impulses,
    # and what it keeps is the full convolution
    modes = [identify.Mode(WN * (1 + 0.37 * k), 0.01, 1.0) for k in range(n_modes)]
    kept = {r.name: r.shaper for r in shaping.recommend(modes, DT)}
    for kind in rec.KINDS:
        name = "*".join([kind] * n_modes)
        unit = rec._design_unit(kind, 0.01, 0.05)
        parts = [rec._tuned(unit, kind, m.wn, m.zeta, 0.1) for m in modes]
        full = shaping.convolve(*parts)
        assert (name in kept) == (len(full) <= MAX_IMPULSES), (name, len(full))
        if name in kept:
            np.testing.assert_array_equal(kept[name].times, full.times)
            np.testing.assert_array_equal(kept[name].amplitudes, full.amplitudes)


# -- the sample period over the whole finite range (issue 20) ----------------------------------------------------

_DBL_MAX = float(np.finfo(np.float64).max)
_EPS = float(np.finfo(np.float64).eps)
with np.errstate(over="ignore"):  # geomspace's last power overflows before it is set to the end point
    WIDE_DT = sorted({*np.geomspace(5e-324, _DBL_MAX, 13).tolist(), 1e-300, 1e300, _DBL_MAX})
WN_DT = 0.4  # rad per sample


def _strict(f, *args, **kwargs):
    """f's result or its exception, with every warning an error (an overflow is no way to refuse)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return f(*args, **kwargs)
        except (ValueError, TypeError) as exc:
            return exc


def test_a_mode_at_dt_dbl_max_is_refused_naming_dt():
    """At dt = DBL_MAX a mode of 0.43 rad per sample (2.4e-310 rad/s) needs delays of several samples: times in s
    beyond the largest float, which flexctl.ImpulseShaper (times in s) cannot hold."""
    out = _strict(shaping.recommend, identify.Mode(0.43 / _DBL_MAX, 0.02, 1.0), _DBL_MAX)
    assert isinstance(out, ValueError) and str(out).startswith("dt: "), out


def test_the_table_prints_huge_delays_in_a_general_format():
    ranking = shaping.recommend(identify.Mode(WN_DT / 1e300, 0.02, 1.0), 1e300)
    lines = ranking.table().splitlines()
    assert max(map(len, lines)) < 80, lines
    for r, line in zip(ranking, lines[1:]):
        assert float(line.split()[-1]) == pytest.approx(r.duration, rel=1e-4)  # %.5g: 5 significant digits
    assert f"delay {ranking.best.duration:.5g} s" in lines[-1]


def test_the_ranking_is_the_same_in_samples_at_every_dt():
    """The residual depends on ``w t`` only and ImpulseShaper's delays on ``t / dt``: a mode of WN_DT rad per
    sample gives the ranking of ``dt = 1`` at every ``dt`` at which ``WN_DT / dt`` is a float and the designs'
    times in s are floats, and else a refusal naming ``dt``, never a warning. Bound on the residuals' difference:
    16 eps (n + phi) as in tests/test_shaping.py (n <= 128 impulses, ``phi`` the largest phase ``w t``)."""
    ref = shaping.recommend(identify.Mode(WN_DT, 0.02, 1.0), 1.0)
    phi = WN_DT * 1.1 * max(r.duration for r in ref)
    bound = 16 * _EPS * (rec.MAX_IMPULSES + phi)
    for dt in WIDE_DT:
        wn = WN_DT / dt
        if not (math.isfinite(wn) and wn > 0.0):
            continue  # no such mode: WN_DT / dt is not a float
        out = _strict(shaping.recommend, identify.Mode(wn, 0.02, 1.0), dt)
        if isinstance(out, BaseException):
            assert str(out).startswith("dt: "), (dt, out)
            # ref's durations are in samples: refused only when even the shortest design's times in s overflow
            assert not math.isfinite(min(r.duration for r in ref) * dt), (dt, "refused although its times fit")
            continue
        assert [r.name for r in out] == [r.name for r in ref], dt
        for a, b in zip(out, ref):
            assert abs(a.residual - b.residual) <= bound, (dt, a.name)
            assert a.duration / dt == pytest.approx(b.duration, rel=4 * _EPS * 65535), (dt, a.name)


# -- the target over the whole of (0, 1) (issue 20) --------------------------------------------------------------

TARGETS = sorted({5e-324, 1e-310, 1e-300, 1e-200, 1e-162, 1e-17, 1e-8, 1e-4, 0.05, 0.5, 0.6, 0.99,
                  1.0 - float(np.finfo(np.float64).eps) / 2})


@pytest.mark.parametrize("target", TARGETS)
def test_every_target_gives_a_ranking_or_a_refusal_naming_target(target):
    """``target`` is the EI designs' ``vtol``: refused (a ValueError naming ``target``, no other exception, no
    warning) exactly when one of shaping's EI designers refuses it as ``vtol``, else a ranking."""
    import warnings

    refused_by_ei = []
    for kind in ("ei", "ei2", "ei3"):
        try:
            getattr(shaping, kind)(WN, 0.0, target)
        except ValueError as exc:
            assert str(exc).startswith("vtol: "), (kind, exc)
            refused_by_ei.append(kind)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if refused_by_ei:
            with pytest.raises(ValueError, match=r"^target: .*\(target is the EI designs' vtol\)$"):
                shaping.recommend(identify.Mode(WN, 0.01, 1.0), DT, target=target)
        else:
            ranking = shaping.recommend(identify.Mode(WN, 0.01, 1.0), DT, target=target)
            assert ranking.target == target and {"ei", "ei2", "ei3"} <= {r.name for r in ranking}
