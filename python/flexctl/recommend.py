"""Which shaper to use for measured modes: a ranked table and a suggested shaper.

For each candidate design (ZV, MZV, ZVD, EI, 2- and 3-hump EI of :mod:`flexctl.shaping`; for several modes the
convolution of one design per mode, every combination up to three modes) the design frequency of each mode's
factor is tuned within ``wn (1 +/- band)`` to minimise the worst residual vibration over that band (the
residual curves are not symmetric about the design frequency once damped), the shaper is realised at the sample
period ``dt`` exactly as :class:`flexctl.ImpulseShaper` runs it (delays between samples split), and its
``residual`` is the worst ``shaping.residual_vibration`` of that realisation over every mode's band. The
ranking trades the vibration left against the delay added, as a printer's resonance calibration suggests a
shaper: designs leaving at most ``target`` come first, shortest first; the rest follow, least residual first.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from . import _core, _shapers, identify
from . import _validate as v
from . import plot as fplot

__all__ = ["Recommendation", "Ranking", "recommend", "realised", "plot", "KINDS", "BAND_POINTS"]

#: Candidate designs, by name.
KINDS = ("zv", "mzv", "zvd", "ei", "ei2", "ei3")
#: Frequencies per mode at which the band's worst residual is evaluated.
BAND_POINTS = 201
#: All combinations of designs are tried up to this many modes (beyond: one design for every mode).
MAX_MIXED_MODES = 3
#: flexctl.ImpulseShaper's capacity: impulses of a design, samples of delay (python/bindings/impulse_shaper.cpp).
MAX_IMPULSES = 128
MAX_DELAY_SAMPLES = 65535
_DBL_MAX = float(np.finfo(np.float64).max)


@dataclass(frozen=True, eq=False)
class Recommendation:
    """One ranked candidate.

    Attributes
    ----------
    name : str
        ``"zv"``, ``"ei2"``, or for several modes ``"zvd*ei"`` (one factor per mode, strongest mode first).
    shaper : Shaper
        The design (continuous-time impulse times); ``flexctl.ImpulseShaper(shaper, dt)`` runs it.
    residual : float
        Worst residual vibration over every mode's band, as a fraction of an unshaped step, of the shaper as
        realised at ``dt``.
    duration : float
        Its delay (the time of its last impulse), s.
    spectrum_residual : float or None
        With a measured spectrum: ``sqrt(sum e V^2 / sum e)``, the share of the spectrum's resonant vibration
        amplitude left, ``e`` the spectrum's excess over its median level and ``V`` the residual curve (the worst
        over the modes' dampings) at the spectrum's frequencies; else None.
    """

    name: str
    shaper: _shapers.Shaper
    residual: float
    duration: float
    spectrum_residual: float | None = None


class Ranking(list):
    """Recommendations, the suggested one first.

    Attributes
    ----------
    modes : list
        The modes it was designed for (``wn``, ``zeta``).
    band, dt, target : float
        The arguments used.
    best : Recommendation
        The first entry.
    """

    def __init__(self, items, modes, band: float, dt: float, target: float):
        super().__init__(items)
        self.modes = list(modes)
        self.band = band
        self.dt = dt
        self.target = target

    @property
    def best(self) -> Recommendation:
        return self[0]

    def table(self) -> str:
        """The ranked table as text, with the suggested shaper on the last line."""
        width = max(6, *(len(r.name) for r in self))
        lines = [f"{'shaper':{width}s} {'residual':>9s} {'duration s':>11s}"]
        for r in self:
            lines.append(f"{r.name:{width}s} {100 * r.residual:8.2f}% {r.duration:11.5g}")
        lines.append(f"suggested shaper: {self.best.name} (residual {100 * self.best.residual:.2f} % over "
                     f"+/-{100 * self.band:g} %, delay {self.best.duration:.5g} s)")
        return "\n".join(lines)


def _design_unit(kind: str, zeta: float, vtol: float) -> _shapers.Shaper | None:
    """The design at wn = 1 rad/s (times scale as 1 / wn for a fixed zeta); None if it does not exist."""
    try:
        if kind.startswith("ei"):
            return getattr(_shapers, kind)(1.0, zeta, vtol)
        return getattr(_shapers, kind)(1.0, zeta)
    except ValueError:
        return None  # e.g. no multi-hump EI for heavy damping


def _scaled(unit: _shapers.Shaper, wn: float, name: str) -> _shapers.Shaper:
    return _shapers.Shaper(unit.amplitudes, unit.times / wn, name)


def _worst(s: _shapers.Shaper, grid: np.ndarray, zeta: float) -> float:
    return float(np.max(_shapers.residual_vibration(s, grid, zeta)))


def _tuned(unit: _shapers.Shaper, kind: str, wn: float, zeta: float, band: float) -> _shapers.Shaper:
    """The design frequency in wn (1 +/- band) that minimises the worst residual over the band (a 41-point
    grid, then a bounded scalar search next to its best point); among near-equal ones the nearest to wn."""
    grid = wn * np.linspace(1.0 - band, 1.0 + band, BAND_POINTS)

    def cost(scale: float) -> float:
        return _worst(_scaled(unit, scale * wn, kind), grid, zeta)

    scales = np.linspace(1.0 - band, 1.0 + band, 41)  # includes 1 (the nominal design)
    costs = np.array([cost(q) for q in scales])
    # where the worst case is flat (an EI's humps), stay nearest the nominal design: shift it only for a gain
    near = np.flatnonzero(costs <= costs.min() * (1.0 + 1e-3) + 1e-9)
    i = int(near[np.argmin(np.abs(scales[near] - 1.0))])
    best = float(scales[i])
    if band > 0.0:
        step = scales[1] - scales[0]
        sol = optimize.minimize_scalar(cost, bounds=(max(best - step, scales[0]), min(best + step, scales[-1])),
                                       method="bounded", options={"xatol": 1e-6})
        if sol.fun < costs[i] * (1.0 - 1e-3):
            best = float(sol.x)
    return _scaled(unit, best * wn, kind)


def _candidate(combo, factor, dt: float, max_duration: float | None):
    """The impulses of the convolution of ``factor(i, combo[i])``, or why it is given up, in bounded work.

    Returns ``("ok", (amplitudes, times))``, or ``("none", 0)`` (a factor's design does not exist),
    ``("short", 0)`` (longer than ``max_duration``), ``("delay", k)`` (its first ``k`` factors already span more
    than MAX_DELAY_SAMPLES samples of ``dt``), ``("impulses", k)`` (more than MAX_IMPULSES impulses once ``k``
    factors are in).

    The factors are asked for one at a time, so that a candidate found too large after ``k`` factors never has
    the others designed (tuning a factor is what costs). Its size is followed on a lower bound that needs no
    later factor: ``_shapers._convolved`` with the coarser tolerance ``tol_c`` (below). Once every factor is in,
    the design is built exactly as :func:`flexctl.shaping.convolve` builds it (merge tolerance ``tol_f``, MERGE_TOLERANCE
    times its duration), stopping as soon as it exceeds MAX_IMPULSES (its count never decreases, see there).

    Why the coarse count is a lower bound of the exact one. Let ``S_j`` be all the (rounded) sums of one impulse
    of each of the first ``j`` factors. The exact partial product ``P_j`` (kept times ``> tol_f`` apart) has a
    kept time within ``j tol_f`` of every point of ``S_j`` (each merge moves a point by at most ``tol_f`` to the
    time kept for it; the rounding of the sums, a few ulps of the duration, is 1e-6 of ``tol_f``). The coarse
    one, ``Q_j``, is a subset of ``S_j`` whose points are ``> tol_c`` apart. With ``tol_c > 2 j tol_f`` two
    points of ``Q_j`` cannot be near the same kept time, so ``|P_j| >= |Q_j|``; and ``|P_n| >= |P_j|``. A
    candidate that fits has ``duration <= MAX_DELAY_SAMPLES dt`` (else it is given up for its delay, which is
    checked first), so ``tol_f <= MERGE_TOLERANCE MAX_DELAY_SAMPLES dt``, and ``tol_c`` is 4 n times that.
    """
    n = len(combo)
    longest = MAX_DELAY_SAMPLES * dt * (1.0 + 1e-9)  # beyond: some tap's delay exceeds the capacity
    tol_c = 4.0 * n * _shapers.MERGE_TOLERANCE * longest
    parts, spent = [], 0.0
    for i, kind in enumerate(combo):
        s = factor(i, kind)
        if s is None:
            return "none", 0
        parts.append(s)
        spent += s.duration  # the float sum _convolved forms: the partial product's duration
        if max_duration is not None and spent > max_duration * (1.0 + 1e-9):
            return "short", 0  # the built design's duration is >= spent (1 - MERGE_TOLERANCE)
        if spent > longest:
            return "delay", i + 1
        if _shapers._convolved(parts, MAX_IMPULSES, tol_c) is None:  # (rebuilt: n^2 / 2 small steps in all)
            return "impulses", i + 1
    exact = _shapers._convolved(parts, MAX_IMPULSES)
    return ("impulses", n) if exact is None else ("ok", exact)


def realised(s: _shapers.Shaper, dt: float) -> _shapers.Shaper:
    """The impulse train :class:`flexctl.ImpulseShaper` applies at ``dt`` (its taps: delays between samples split).

    Parameters
    ----------
    s : Shaper
        The designed shaper (amplitudes and times in s).
    dt : float
        Sample period, s, finite and > 0.

    Returns
    -------
    Shaper
        The realised shaper: the taps' weights at their delays times ``dt``, in s.

    Raises
    ------
    TypeError
        ``s`` is not a shaper (an object with ``amplitudes`` and ``times``).
    ValueError
        ``dt`` not finite and > 0; the message starts with ``dt``.
    """
    delays, weights = _core.ImpulseShaper(s, dt).taps
    return _shapers.custom(weights, np.asarray(delays, dtype=np.float64) * dt)


def _as_modes(modes_or_psd):
    """(list of (wn, zeta), (f_hz, psd) or None)."""
    if hasattr(modes_or_psd, "wn"):
        modes_or_psd = [modes_or_psd]
    if isinstance(modes_or_psd, (list, tuple)) and modes_or_psd and all(hasattr(m, "wn") for m in modes_or_psd):
        out = []
        for i, m in enumerate(modes_or_psd):
            try:
                wn = v.positive(m.wn, "wn")
                zeta = v.damping(getattr(m, "zeta", 0.0))
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"modes: mode {i}: {exc}") from None
            out.append((wn, zeta))
        return out, None
    if isinstance(modes_or_psd, (list, tuple)) and len(modes_or_psd) == 2 and not any(
            hasattr(m, "wn") for m in modes_or_psd):
        f_hz, p = modes_or_psd
        found = identify.modes_from_psd(f_hz, p)
        return [(m.wn, m.zeta) for m in found], (np.asarray(f_hz, dtype=np.float64), np.asarray(p, dtype=np.float64))
    raise TypeError("modes: expected a Mode (anything with .wn and .zeta), a list of them, or a (f_hz, psd) pair")


def recommend(modes, dt: float, band: float = 0.1, max_duration: float | None = None,
              target: float = 0.05) -> Ranking:
    """Rank the shapers for the given modes; the first entry is the suggested one.

    Parameters
    ----------
    modes : Mode, list of Mode, or (f_hz, psd)
        Modes (anything with ``wn`` in rad/s and ``zeta``; e.g. :func:`flexctl.identify.modes`'s result), or a
        measured spectrum, whose modes are found by :func:`flexctl.identify.modes_from_psd` (and which then
        also gives each entry's ``spectrum_residual``).
    dt : float
        Sample period the shaper will run at, s; every band must lie below the Nyquist frequency.
    band : float
        Relative frequency uncertainty in [0, 0.5): the residual is the worst over ``wn (1 +/- band)``.
    max_duration : float, optional
        Leave out designs whose delay exceeds this, s. Designs that :class:`flexctl.ImpulseShaper` cannot hold
        at ``dt`` (more than 128 impulses or 65535 samples of delay) are left out too, each given up as soon as
        the factors convolved so far exceed that (the work is polynomial in the number of modes).
    target : float
        Residual deemed good enough, in (0, 1) (also the EI designs' ``vtol``): those at or below it are
        ranked shortest first, ahead of the rest. A target at which an EI design cannot be set up (far below
        1e-4 or above 0.5, see :func:`flexctl.shaping.ei2`) is refused.

    Returns
    -------
    Ranking
        A list of :class:`Recommendation`; ``.best`` (the first) is the suggestion, ``.table()`` the text.

    Raises
    ------
    ValueError
        Naming ``modes`` (empty, bad mode; no candidate fits 128 impulses), ``dt`` (a band above the Nyquist
        frequency; no candidate fits 65535 samples of delay; every design's impulse times in s overflow, as at
        ``dt`` near DBL_MAX), ``band``,
        ``target`` or ``max_duration`` (no design that short), or the spectrum's input (``f_hz``, ``psd``).
    """
    dt = v.positive(dt, "dt")
    band = v.real(band, "band")
    if not 0.0 <= band < 0.5:
        raise ValueError(f"band: must lie in [0, 0.5), got {band}")
    target = v.open_unit(target, "target")
    if max_duration is not None:
        max_duration = v.positive(max_duration, "max_duration")
    if isinstance(modes, (list, tuple)) and len(modes) == 0:
        raise ValueError("modes: at least one mode is required")
    mode_list, spectrum = _as_modes(modes)
    for wn, _ in mode_list:
        if wn * (1.0 + band) * dt >= math.pi:
            raise ValueError(f"dt: the mode at {wn / (2 * math.pi):.6g} Hz (+{100 * band:g} %) lies above the "
                             f"Nyquist frequency {0.5 / dt:.6g} Hz")
    grids = [(wn * np.linspace(1.0 - band, 1.0 + band, BAND_POINTS), zeta) for wn, zeta in mode_list]
    # one tuned factor per (mode, design), made when a candidate first needs it: a candidate that cannot fit is
    # given up after its first few factors, so the factors of the modes after those are never designed
    units, factors = {}, {}
    for kind in KINDS:
        if kind.startswith("ei"):
            # target is the EI designs' vtol: one that cannot be set up is refused as shaping's EI designers
            # refuse it (which vtol fit depends on vtol alone, not on zeta), not silently left out
            try:
                units[kind, 0.0] = getattr(_shapers, kind)(1.0, 0.0, target)
            except ValueError as exc:
                if not str(exc).startswith("vtol: "):
                    raise
                raise ValueError(f"target: {str(exc)[6:]} (target is the EI designs' vtol)") from None
    unrepresentable = []  # (name, mode): a factor whose impulse times in s exceed the largest float

    def factor(i: int, kind: str) -> _shapers.Shaper | None:
        if (i, kind) not in factors:
            wn, zeta = mode_list[i]
            if (kind, zeta) not in units:
                units[kind, zeta] = _design_unit(kind, zeta, target)
            unit = units[kind, zeta]
            if unit is not None and not math.isfinite(unit.duration / ((1.0 - band) * wn)):
                # its tuned times (at most duration / ((1 - band) wn) s) are not floats: flexctl.ImpulseShaper
                # takes times in s, so it cannot hold this design at any dt (at dt near DBL_MAX a mode of
                # wn dt ~ 1 rad per sample needs delays of several samples, beyond the largest float in s)
                unrepresentable.append((kind, i))
                unit = None
            factors[i, kind] = None if unit is None else _tuned(unit, kind, wn, zeta, band)
        return factors[i, kind]

    if len(mode_list) <= MAX_MIXED_MODES:
        combos = itertools.product(KINDS, repeat=len(mode_list))
    else:
        combos = ([k] * len(mode_list) for k in KINDS)
    entries = []
    too_many, too_long = [], []  # (name, factors built before it was given up)
    for combo in combos:
        name = "*".join(combo)
        status, built = _candidate(combo, factor, dt, max_duration)
        if status in ("none", "short"):
            continue  # a factor's design does not exist (heavy damping), or longer than max_duration
        if status == "impulses":
            too_many.append((name, built))
            continue
        if status == "delay":
            too_long.append((name, built))
            continue
        s = _shapers.Shaper(*built, name=name)
        if max_duration is not None and s.duration > max_duration:
            continue
        try:
            run = realised(s, dt)
        except ValueError:
            too_long.append((name, len(combo)))  # a longer delay than flexctl.ImpulseShaper holds at this dt
            continue
        residual = max(_worst(run, grid, zeta) for grid, zeta in grids)
        spectral = None
        if spectrum is not None:
            f, p = spectrum
            pos = f > 0.0
            # the resonant part: what stands above the spectrum's median level (broadband noise is not shaped away)
            excess = np.clip(p[pos] - np.median(p[pos]), 0.0, None)
            curve = np.max([_shapers.residual_vibration(run, 2 * np.pi * f[pos], z) for _, z in mode_list], axis=0)
            spectral = float(np.sqrt(np.sum(excess * curve**2) / np.sum(excess)))
        entries.append(Recommendation(name, s, residual, s.duration, spectral))
    if not entries and too_many:
        name, k = max(too_many, key=lambda e: e[1])
        also = (f"; {len(too_long)} more need more than {MAX_DELAY_SAMPLES} samples of delay at dt = {dt!r} s"
                if too_long else "")
        raise ValueError(f"modes: no design for these {len(mode_list)} modes fits flexctl.ImpulseShaper's "
                         f"{MAX_IMPULSES} impulses: every candidate convolves one factor per mode and has more "
                         f"(the furthest, {name}, exceeds {MAX_IMPULSES} after {k} of its {len(mode_list)} factors){also}; shape "
                         "fewer modes at once (the strongest), or shape the others elsewhere")
    if not entries and unrepresentable:
        raise ValueError(f"dt: no design fits flexctl.ImpulseShaper at dt = {dt!r} s: the modes' designs need "
                         "delays of several samples, whose impulse times in s exceed the largest float "
                         f"({_DBL_MAX!r}); use a shorter sample period (or measure time in other units)")
    if not entries and too_long:
        raise ValueError(f"dt: no design fits flexctl.ImpulseShaper at dt = {dt!r} s (at most "
                         f"{MAX_DELAY_SAMPLES} samples of delay): use a longer sample period")
    if not entries:
        raise ValueError(f"max_duration: no design is as short as {max_duration} s")
    good = sorted((e for e in entries if e.residual <= target * (1.0 + 1e-6)), key=lambda e: (e.duration, e.residual))
    rest = sorted((e for e in entries if e.residual > target * (1.0 + 1e-6)), key=lambda e: (e.residual, e.duration))
    return Ranking(good + rest, mode_list, band, dt, target)


def plot(ranking: Ranking, path: str, y=None, dt: float | None = None, spectrum=None, show: int = 6) -> None:
    """Save a figure: the spectrum with the modes marked, and the residual curves of the ``show`` best entries
    over frequency with each mode's band shaded, the suggested shaper drawn bold. The spectrum is ``spectrum``
    (``(f_hz, psd)``) or, from a record ``y`` sampled every ``dt``, its Hann-windowed periodogram. Drawn
    through :mod:`flexctl.plot` (needs matplotlib).

    Parameters
    ----------
    ranking : Ranking
        The result of :func:`recommend`: its modes, band, sample period, target and ranked entries.
    path : str or os.PathLike
        File to write; the format from the extension (``.png`` when there is none).
    y : array_like, shape (n,), optional
        A record to draw the spectrum of (one Hann-windowed segment, :func:`flexctl.identify.psd`); used only
        when ``spectrum`` is None.
    dt : float, optional
        Sample period of ``y``, s, > 0; needed with ``y``.
    spectrum : tuple of array_like, optional
        ``(f_hz, psd)`` to draw in the top panel; without it and without ``y`` only the mode bands are shaded.
    show : int, optional
        How many of the best entries get a residual curve.

    Returns
    -------
    None
        The figure is written to ``path``.

    Raises
    ------
    ImportError
        matplotlib is not installed.
    ValueError
        ``y``, ``dt`` or ``path`` invalid; the message starts with the parameter's name.
    """
    if spectrum is None and y is not None:
        spectrum = identify.psd(y, dt, nperseg=np.size(y))  # one Hann-windowed segment: the finest resolution
    fig, (ax1, ax2) = fplot.figure(2, 1, size=(8, 7), sharex=True)
    f_top = max(wn for wn, _ in ranking.modes) * (1.0 + ranking.band) * 2.0 / (2 * np.pi)
    f = np.linspace(f_top / 2000, f_top, 2000)
    if spectrum is not None:
        fplot.spectrum(*spectrum, modes=ranking.modes, band=ranking.band, xlabel=None,
                       title="spectrum and identified modes", ax=ax1)
    else:
        fplot.shade_modes(ax1, ranking.modes, ranking.band)
    fplot.shade_modes(ax2, ranking.modes, ranking.band, label=f"+/-{100 * ranking.band:g} % bands")
    for j, r in enumerate(ranking[:show]):
        run = realised(r.shaper, ranking.dt)
        curve = np.max([_shapers.residual_vibration(run, 2 * np.pi * f, z) for _, z in ranking.modes], axis=0)
        ax2.plot(f, curve, lw=2.5 if j == 0 else 1,
                 label=f"{r.name} ({100 * r.residual:.1f} %, {1e3 * r.duration:.0f} ms)" + (" <- suggested" if j == 0 else ""))
    ax2.axhline(ranking.target, color="gray", ls=":", lw=1)
    ax1.set(xlim=(0, f_top))
    fplot.style(ax2, xlabel="f [Hz]", ylabel="residual vibration", ylim=(0, 1.05),
                title=f"suggested shaper: {ranking.best.name}")
    fplot.save(fig, path)

