"""Lightly damped modes from measurements: a time response (free decay or step) or a spectrum.

Time series (:func:`modes`)
    The record is modelled as an offset and a ramp plus damped sinusoids and slow exponentials,
    ``y_k = c + r t_k + sum_i exp(-zeta_i wn_i t_k) (a_i cos(wd_i t_k) + b_i sin(wd_i t_k)) + ...``, ``t_k = k dt``.
    The offset, the ramp, the slow exponentials and any oscillatory term that completes less than one period in
    the record are the record's drift: fitted, so that they do not bias the modes, and never reported as modes.
    Starting values come from the eigensystem realisation algorithm (ERA) of Juang & Pappa, "An eigensystem
    realization algorithm for modal parameter identification and model reduction", J. Guidance, Control, and
    Dynamics 8(5), 1985: the record's Hankel matrix ``H_jk = y_(j+k)`` is truncated to its significant singular
    vectors ``U``, whose shift invariance ``U_(1:) = U_(:-1) A`` gives the discrete poles ``z = eig(A)``
    (eq. 29-34 of that paper, here with the output record itself as the "Markov parameters", as for a free
    response); ``s = log(z) / dt``. The rank is the number of singular values above the noise threshold of
    Gavish & Donoho, "The optimal hard threshold for singular values is 4/sqrt(3)", IEEE Trans. Inf. Theory
    60(8), 2014 (eq. 4-5, unknown noise level). A finely sampled record is also looked at through block means
    of 8, 64, ... samples (a block mean of ``z^k`` is ``z^k`` times a constant: the poles become ``z^stride``), so
    that slow modes span the Hankel matrix's rows. The frequencies and dampings are then refined by nonlinear
    least squares (scipy.optimize.least_squares, the amplitudes solved linearly for each trial: variable
    projection; a long record is subsampled for this step), and a mode is kept when its energy in the record is
    well above the noise's (``sum_k m_k^2 >= DETECTION * sigma^2``, a matched-filter test).

Spectrum (:func:`modes_from_psd`)
    Peaks of a power spectral density (or |frequency response|^2) are fitted, in the log domain, with a floor
    plus one second-order resonance per peak, ``P_i (2 zeta_i)^2 / ((1 - r^2)^2 + (2 zeta_i r)^2)``,
    ``r = f / f_i``: ``P_i`` is the term's value at its natural frequency. Starting damping from the half-power
    bandwidth, ``zeta ~ (f_2 - f_1) / (2 f_i)``.

Both return :class:`Modes`, a list of :class:`Mode` (strongest first) that also carries the fit quality.
Neither depends on the data's units: records and spectra are divided by a power of two (exact in binary floating
point) before they are analysed, time is counted in samples, and spectral frequencies are fitted relative to their
peak bin, so that a record scaled by any factor in the float range gives the same modes (amplitudes scaled), and
so does any ``dt`` from ``DT_MIN`` to the largest float (frequencies scaled).
Bad data raise ValueError (TypeError for what is not a number) whose message starts with the parameter's name
(``y``, ``dt``, ``f_hz``, ``psd``, ``n_modes``, ``nperseg``, ``path``).
"""

from __future__ import annotations

import codecs
import math
import os
import re
import stat
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, signal

from . import _validate as v

__all__ = ["Mode", "Modes", "modes", "modes_from_psd", "psd", "read_csv", "DT_MIN", "MIN_SAMPLES", "ZETA_MAX"]

#: Fewest samples (time series) or frequency bins (spectrum) accepted.
MIN_SAMPLES = 32
#: Modes damped more than this are not "lightly damped" and are not reported.
ZETA_MAX = 0.3
#: Matched-filter threshold: a mode's energy in the record over the noise variance.
DETECTION = 50.0
#: Largest Hankel matrix (rows x columns) used for the starting values.
_HANKEL_ROWS = 120
_HANKEL_COLS = 4000
#: Samples used by the nonlinear refinement (a longer record is subsampled for it).
_FIT_SAMPLES = 8000
#: Least prominent spectral peak (natural log of the height ratio to its surroundings) taken as a mode.
PEAK_PROMINENCE = math.log(4.0)
#: Smallest spectral peak, above the median level, as a fraction of the tallest one.
PEAK_HEIGHT = 0.01


@dataclass(frozen=True)
class Mode:
    """One identified mode.

    Attributes
    ----------
    wn : float
        Natural frequency, rad/s.
    zeta : float
        Damping ratio.
    amplitude : float
        Its size in the input's units: for a time series the initial amplitude of the damped sinusoid, for a
        spectrum the resonance term's value at ``wn`` (PSD units).
    phase : float
        Time series: phase of the sinusoid at t = 0, rad (``amplitude cos(wd t + phase)``); spectrum: 0.
    """

    wn: float
    zeta: float
    amplitude: float
    phase: float = 0.0

    @property
    def f_hz(self) -> float:
        """Natural frequency in Hz."""
        return self.wn / (2.0 * math.pi)

    @property
    def wd(self) -> float:
        """Damped natural frequency, rad/s."""
        return self.wn * math.sqrt(1.0 - self.zeta * self.zeta)


class Modes(list):
    """The identified modes, strongest first, with the fit's quality.

    Attributes
    ----------
    nrmse : float
        ``rms(data - fit) / rms(data - mean(data))``: 0 is a perfect fit, 1 no better than the mean.
    noise_rms : float
        ``rms(data - fit)`` in the data's units.
    fitted : numpy.ndarray
        The fitted model at the data's samples (time series) or frequencies (spectrum), clipped to the float
        range (a model of data that reach the largest float may pass it by its rounding).
    """

    def __init__(self, items, nrmse: float, noise_rms: float, fitted: np.ndarray):
        super().__init__(items)
        self.nrmse = float(nrmse)
        self.noise_rms = float(noise_rms)
        self.fitted = fitted

    def __repr__(self) -> str:
        return f"Modes({list.__repr__(self)}, nrmse={self.nrmse:.3g})"


def _n_modes(n_modes):
    return None if n_modes is None else v.integer(n_modes, "n_modes", 1)


#: Smallest sample period: the Nyquist frequency ``pi / dt`` (rad/s) must be a finite float.
DT_MIN = math.pi / float(np.finfo(np.float64).max)
#: Relative spread (peak to peak over the largest magnitude) below which a record counts as constant: a few
#: thousand units of rounding (2**-52), below which a record's variations are its own rounding.
_CONSTANT = 1e-12


def _sample_period(dt) -> float:
    dt = v.positive(dt, "dt")
    if dt < DT_MIN:
        raise ValueError(f"dt: must be at least pi / DBL_MAX = {DT_MIN:.6g} s (the Nyquist frequency pi / dt must "
                         f"be a finite float), got {dt:g}")
    return dt


def _record(y, name: str) -> np.ndarray:
    a = v.real_array(y, name)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = int(np.argmax(~np.isfinite(a)))
        raise ValueError(f"{name}: must be finite (sample {bad} is {a[bad]})")
    if a.size < MIN_SAMPLES:
        raise ValueError(f"{name}: too short, {a.size} samples (at least {MIN_SAMPLES} are needed)")
    # relative, so that the test does not depend on the record's units (and max - min cannot overflow)
    top = float(np.max(np.abs(a)))
    if not float(np.max(a) / 2.0 - np.min(a) / 2.0) > 0.5 * _CONSTANT * top:
        raise ValueError(f"{name}: is constant (nothing vibrates in it)")
    return a


def _exponent(a: np.ndarray) -> int:
    """``e`` with ``max|a| * 2**-e`` in [0.5, 1): dividing by ``2**e`` is exact (no rounding) for every sample that
    stays a normal float, so the analysis of ``a * 2**-e`` does not depend on the record's scale."""
    return math.frexp(float(np.max(np.abs(a))))[1]


def _scaled(x: float, e: int, name: str, what: str) -> float:
    """``x * 2**e``, or ValueError naming ``name`` when it is not a finite float."""
    try:
        return math.ldexp(x, e)
    except OverflowError:
        raise ValueError(f"{name}: {what} exceeds the largest float") from None


def _gavish_donoho_rank(sv: np.ndarray, shape: tuple[int, int]) -> int:
    """Singular values above the optimal hard threshold for an unknown noise level (Gavish & Donoho eq. 4-5)."""
    beta = min(shape) / max(shape)
    omega = 0.56 * beta**3 - 0.95 * beta**2 + 1.82 * beta + 1.43
    return int(np.sum(sv > omega * np.median(sv)))


def _era_poles(y: np.ndarray, order: int | None) -> np.ndarray:
    """Discrete poles from the shift invariance of the record's Hankel matrix (Juang & Pappa 1985)."""
    n = y.size
    rows = min(_HANKEL_ROWS, n // 3)
    starts = np.arange(n - rows + 1)
    if starts.size > _HANKEL_COLS:
        starts = np.unique(np.linspace(0, n - rows, _HANKEL_COLS).round().astype(int))
    hankel = y[starts[None, :] + np.arange(rows)[:, None]]
    # the left singular vectors and values from the (rows x rows) Gram matrix: cheap for long records
    ev, u = linalg.eigh(hankel @ hankel.T)
    ev, u = ev[::-1], u[:, ::-1]
    sv = np.sqrt(np.clip(ev, 0.0, None))
    rank = min(_gavish_donoho_rank(sv, hankel.shape), int(np.sum(sv > 1e-7 * sv[0])))
    if order is not None:
        rank = max(rank, order)
    rank = int(min(max(rank, 1), rows - 1))
    ur = u[:, :rank]
    a = np.linalg.lstsq(ur[:-1], ur[1:], rcond=None)[0]
    return linalg.eigvals(a)


def _candidates(yn: np.ndarray, order: int | None):
    """Starting (wn, zeta) of the oscillatory poles and the rates of the real ones, from ERA passes, per sample
    (rad/sample: the record's time unit is its sample period, so that nothing depends on ``dt``'s size).

    A Hankel matrix of at most _HANKEL_ROWS rows spans only ``rows`` samples: slow modes of a finely sampled
    record need a coarser look. Pass p uses block means over ``stride`` samples (a block mean of ``z^k`` is
    ``z^k`` times a constant, so the poles stay ``z^stride`` exactly) and keeps the poles it resolves well,
    ``wn stride <= pi / 2`` (pass 1: up to Nyquist). A mode seen by several passes is taken from the coarsest.
    """
    strides = [1]
    while yn.size // (strides[-1] * 8) >= 3 * _HANKEL_ROWS:
        strides.append(strides[-1] * 8)
    wn_all, zeta_all, rates = [], [], np.zeros(0)
    for stride in reversed(strides):
        m = yn.size // stride
        blocks = yn[: m * stride].reshape(m, stride).mean(axis=1)
        z = _era_poles(blocks, order)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            s = np.log(z.astype(complex)) / stride
        s = s[np.isfinite(s)]
        osc = s[(s.imag > 0.0) & (np.abs(s) > 0.0)]
        top = math.pi if stride == 1 else math.pi / 2
        for p in osc:
            wn = abs(p)
            if wn * stride <= top and all(abs(wn - w) > 0.02 * w for w in wn_all):
                wn_all.append(wn)
                zeta_all.append(float(np.clip(-p.real / wn, 1e-4, 0.95)))
        if stride == 1:
            # slow real poles (a step's approach to its final value, drift), kept so that they do not bias
            # the modes
            real = s[(np.abs(s.imag) < 1e-9) & (s.real < 0.0)]
            rates = np.sort(-real.real)[:2]
    return np.array(wn_all), np.array(zeta_all), rates


def _basis(params: np.ndarray, n_osc: int, n_real: int, t: np.ndarray, span: float) -> np.ndarray:
    """Columns: 1 and the ramp ``t / span`` (offset and drift), then per oscillatory term e cos, e sin, then per
    real pole exp(-rate t)."""
    cols = [np.ones_like(t), t / span]
    for i in range(n_osc):
        wn, zeta = params[2 * i], params[2 * i + 1]
        e = np.exp(-zeta * wn * t)
        wd = wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))
        cols += [e * np.cos(wd * t), e * np.sin(wd * t)]
    for j in range(n_real):
        cols.append(np.exp(-params[2 * n_osc + j] * t))
    return np.column_stack(cols)


#: Leading columns of the basis that are not oscillatory terms (the offset and the ramp).
_TREND = 2


def _linear_fit(params, n_osc, n_real, t, y, span):
    """Variable projection: the amplitudes are linear, solved for every set of poles."""
    basis = _basis(params, n_osc, n_real, t, span)
    coef = linalg.lstsq(basis, y, lapack_driver="gelsy", check_finite=False)[0]
    return coef, basis @ coef


def _energies(params, n_osc, n_real, t, y, span) -> np.ndarray:
    """Energy (sum of squares over the record) of each oscillatory term of the linear fit."""
    coef, _ = _linear_fit(params, n_osc, n_real, t, y, span)
    basis = _basis(params, n_osc, 0, t, span)
    return np.array([float(np.sum((basis[:, _TREND + 2 * i: _TREND + 2 + 2 * i]
                                   @ coef[_TREND + 2 * i: _TREND + 2 + 2 * i]) ** 2))
                     for i in range(n_osc)])


def modes(y, dt: float, n_modes: int | None = None) -> Modes:
    """Lightly damped modes of a measured free decay or step response.

    The analysis does not depend on the record's scale or on the size of ``dt``: the record is divided by a power
    of two (exact) and time is counted in samples, so a record scaled by any factor (from the smallest normal
    float up to the largest) gives the same frequencies and dampings, up to the rounding of the scaled samples,
    and amplitudes scaled by that factor.

    Parameters
    ----------
    y : array_like, shape (n,)
        The response sampled every ``dt`` (at least ``MIN_SAMPLES`` finite samples, not constant). A step
        response's final value and the record's drift (offset, ramp, slow exponentials, any term completing less
        than one period in the record) are fitted, not reported.
    dt : float
        Sample period, s, at least ``DT_MIN`` (the Nyquist frequency ``pi / dt`` must be a finite float).
    n_modes : int, optional
        How many modes to return (the strongest). By default every mode whose energy in the record is well
        above the noise's (``DETECTION``) and whose damping is at most ``ZETA_MAX``.

    Returns
    -------
    Modes
        Strongest (largest ``amplitude``) first; ``.nrmse`` and ``.noise_rms`` tell how well the model fits.
        Every mode completes at least one damped period in the record (``wd (n - 1) dt >= 2 pi``).

    Raises
    ------
    ValueError
        Naming ``y`` (too short, constant, non-finite, no mode), ``dt`` (not finite, not >= ``DT_MIN``) or
        ``n_modes`` (fewer modes found than asked).
    TypeError
        Naming ``y``, ``dt`` or ``n_modes`` for values that are not numbers.
    """
    y = _record(y, "y")
    dt = _sample_period(dt)
    want = _n_modes(n_modes)
    n = y.size
    # the record divided by a power of two (exact: max |yq| in [0.5, 1)), time in samples
    ey = _exponent(y)
    yq = np.ldexp(y, -ey)
    t = np.arange(n, dtype=np.float64)
    span = float(n - 1)
    # a term of fewer than one period in the record is drift, not a mode (it is fitted, not reported)
    slowest = 2.0 * math.pi / span
    centre = float(np.mean(yq))
    scale = float(np.std(yq))
    yn = (yq - centre) / scale
    wn0, zeta0, rates = _candidates(yn, None if want is None else 2 * want + 1)
    # drift: the slowest oscillatory poles below one period in the record (at most 2), fitted and not reported
    drift = np.argsort(wn0)[: 2]
    drift = drift[wn0[drift] < slowest]
    n_drift = drift.size
    drift_params = np.column_stack((wn0[drift], zeta0[drift])).ravel()
    is_mode = wn0 >= slowest
    wn0, zeta0 = wn0[is_mode], zeta0[is_mode]
    # lightly damped candidates only (at most 16, the least damped), then those carrying energy
    keep = np.argsort(zeta0)[: min(16, wn0.size)]
    keep = keep[zeta0[keep] <= 2 * ZETA_MAX]
    n_osc = keep.size
    params = np.concatenate((np.column_stack((wn0[keep], zeta0[keep])).ravel(), drift_params, rates))
    n_real = rates.size
    n_all = n_osc + n_drift
    # refine only the candidates that carry energy at the ERA's poles (the rest fit noise)
    energy = _energies(params, n_all, n_real, t, yn, span)[:n_osc]
    sigma2 = float(np.mean((_linear_fit(params, n_all, n_real, t, yn, span)[1] - yn) ** 2))
    strong = np.argsort(-energy)[: (6 if want is None else max(6, want))]
    strong = np.sort(strong[energy[strong] >= 0.25 * DETECTION * max(sigma2, 1e-30)])
    params = np.concatenate((params[:2 * n_osc].reshape(-1, 2)[strong].ravel(), drift_params, rates))
    n_osc = strong.size
    n_all = n_osc + n_drift

    # the nonlinear refinement on every k-th sample of a long record (samples of exponentials are exponentials;
    # k keeps the fastest candidate below half the reduced Nyquist frequency); the amplitudes use every sample
    fastest = float(np.max(params[: 2 * n_osc: 2])) if n_osc else 0.0
    k = max(1, min(n // _FIT_SAMPLES, int(math.pi / 2 / max(fastest, 1e-300))))
    tk, yk = t[::k], yn[::k]

    def residuals(p):
        return _linear_fit(p, n_all, n_real, tk, yk, span)[1] - yk

    # bounds per sample: modes from one period in the record to Nyquist, drift below one period
    nyq = math.pi
    lo = np.concatenate((np.tile([slowest, 0.0], n_osc), np.tile([1e-9 * slowest, 0.0], n_drift),
                         np.zeros(n_real)))
    hi = np.concatenate((np.tile([nyq, 0.99], n_osc), np.tile([slowest, 0.99], n_drift), np.full(n_real, 10.0)))
    params = np.clip(params, lo + 1e-12 * (hi - lo), hi - 1e-9 * (hi - lo))
    if params.size:
        sol = optimize.least_squares(residuals, params, bounds=(lo, hi), x_scale="jac", method="trf",
                                     xtol=1e-12, ftol=1e-12, max_nfev=200)
        params = sol.x
    coef, fit = _linear_fit(params, n_all, n_real, t, yn, span)
    sigma2 = float(np.mean((fit - yn) ** 2))
    energy = _energies(params, n_all, n_real, t, yn, span)
    found = []
    for i in range(n_osc):
        wn, zeta = float(params[2 * i]), float(params[2 * i + 1])
        a, b = float(coef[_TREND + 2 * i]) * scale, float(coef[_TREND + 1 + 2 * i]) * scale
        if zeta > ZETA_MAX or wn >= 0.98 * nyq or wn * math.sqrt(1.0 - zeta * zeta) < slowest:
            continue
        if want is None and energy[i] < DETECTION * max(sigma2, 1e-30):
            continue
        amplitude = math.hypot(a, b)
        found.append((amplitude, Mode(wn / dt, zeta, _scaled(amplitude, ey, "y", "a mode's amplitude"),
                                      math.atan2(-b, a))))
    found.sort(key=lambda m: -m[0])
    found = _distinct([m for _, m in found])
    if want is not None:
        if len(found) < want:
            raise ValueError(f"n_modes: asked for {want} modes, the record shows {len(found)} lightly damped "
                             f"one(s) (zeta <= {ZETA_MAX})")
        found = found[:want]
    if not found:
        raise ValueError(f"y: no lightly damped mode (zeta <= {ZETA_MAX}) stands out of the noise")
    fitted_q = fit * scale + centre
    noise_q = float(np.sqrt(np.mean((yq - fitted_q) ** 2)))
    return Modes(found, noise_q / scale, _scaled(noise_q, ey, "y", "the fit's residual (rms)"),
                 _unscaled_model(fitted_q, ey))


def _unscaled_model(model_q: np.ndarray, e: int) -> np.ndarray:
    """``model_q * 2**e``, clipped to the float range: a model of data that reach the largest float may pass it by
    its rounding."""
    big = float(np.finfo(np.float64).max)
    with np.errstate(over="ignore"):
        return np.clip(np.ldexp(model_q, e), -big, big)


def _distinct(found: list[Mode]) -> list[Mode]:
    """Drop a weaker mode that is the same as a stronger one (two poles fitted to one resonance)."""
    out: list[Mode] = []
    for m in found:
        if all(abs(m.wn - o.wn) > 1e-3 * o.wn for o in out):
            out.append(m)
    return out


def psd(y, dt: float, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(f_hz, psd)`` of a record by Welch's method (scipy.signal.welch, Hann window, mean removed).

    ``nperseg`` defaults to a quarter of the record (at most 4096), i.e. about seven averaged segments.

    Parameters
    ----------
    y : array_like, shape (n,)
        The record: real, finite, not constant, at least ``MIN_SAMPLES`` samples.
    dt : float
        Sample period, s, at least ``DT_MIN``.
    nperseg : int, optional
        Samples per segment, >= 8 (capped at the record's length); by default ``y.size // 4``, at least
        ``MIN_SAMPLES`` and at most 4096.

    Returns
    -------
    f_hz : ndarray
        Frequencies, Hz, from 0 to the Nyquist frequency ``1 / (2 dt)``.
    psd : ndarray
        The power spectral density at ``f_hz`` (scipy's ``"density"`` scaling).

    Raises
    ------
    TypeError
        ``y`` or ``dt`` not real numbers, or ``nperseg`` not an integer.
    ValueError
        A parameter out of range, or a spectrum (about ``y**2 dt``) outside the range of normal floats; the message
        starts with the parameter's name.
    """
    y = _record(y, "y")
    dt = _sample_period(dt)
    if nperseg is None:
        nperseg = int(min(4096, max(MIN_SAMPLES, y.size // 4)))
    nperseg = v.integer(nperseg, "nperseg", 8)
    # Welch's estimate is quadratic in the record: of y * 2**-e it is exactly 4**-e times that of y (every
    # operation scales exactly by a power of two), without overflowing or underflowing on the way
    e = _exponent(y)
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        f, pq = signal.welch(np.ldexp(y, -e), fs=1.0 / dt, nperseg=min(nperseg, y.size), detrend="constant")
        p = np.ldexp(pq, 2 * e)
    if not (np.all(np.isfinite(f)) and np.all(np.diff(f) > 0.0)):
        raise ValueError(f"dt: the spectrum's frequencies, 0 to 1 / (2 dt) in steps of 1 / (nperseg dt), are not "
                         f"distinct finite floats at dt = {dt:g} s")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"y: its power spectral density (about y**2 dt, |y| up to {float(np.max(np.abs(y))):g}, "
                         f"dt = {dt:g} s) exceeds the largest float")
    if not float(np.max(p)) >= np.finfo(np.float64).tiny:
        raise ValueError(f"y: its power spectral density (about y**2 dt, |y| up to {float(np.max(np.abs(y))):g}, "
                         f"dt = {dt:g} s) is below the smallest normal float")
    return f, p


def _resonance(f, fn, zeta):
    r = f / fn
    return (2.0 * zeta) ** 2 / ((1.0 - r * r) ** 2 + (2.0 * zeta * r) ** 2)


def modes_from_psd(f_hz, psd, n_modes: int | None = None) -> Modes:
    """Lightly damped modes from a power spectral density or a frequency response's squared magnitude.

    Parameters
    ----------
    f_hz : array_like, shape (n,)
        Frequencies, Hz, >= 0 and strictly ascending (e.g. from :func:`psd` or scipy.signal.welch).
    psd : array_like, shape (n,)
        Non-negative spectrum at ``f_hz`` (at least ``MIN_SAMPLES`` bins, not constant).
    n_modes : int, optional
        How many modes to return (the strongest); by default every peak standing at least ``PEAK_PROMINENCE``
        (natural log) above its surroundings.

    Returns
    -------
    Modes
        Strongest (largest peak term) first; ``amplitude`` is the resonance term at ``wn`` in PSD units and
        ``.nrmse``/``.noise_rms`` are those of the fitted spectrum.

    Raises
    ------
    ValueError
        Naming ``f_hz`` (not ascending, negative, not finite, wrong length), ``psd`` (too short, constant,
        negative, non-finite, no peak) or ``n_modes``.
    """
    # what is wrong with the pair first (lengths, then negative bins), before what the record checks would
    # report of psd alone (too short, constant)
    p = v.real_array(psd, "psd")
    f = v.real_array(f_hz, "f_hz")
    if p.ndim == 1 and (f.ndim != 1 or f.size != p.size):
        raise ValueError(f"f_hz: expected {p.size} frequencies, one per psd value (f_hz and psd differ in length), "
                         f"got shape {f.shape}")
    if p.ndim == 1 and np.any(p < 0.0):
        bad = int(np.argmax(p < 0.0))
        raise ValueError(f"psd: must be >= 0 (a power spectral density; bin {bad} is {float(p[bad])!r})")
    p = _record(p, "psd")
    if not np.all(np.isfinite(f)):
        raise ValueError("f_hz: must be finite")
    if np.any(f < 0.0) or np.any(np.diff(f) <= 0.0):
        raise ValueError("f_hz: must be >= 0 and strictly ascending")
    want = _n_modes(n_modes)
    # bins at 0 Hz (the mean) and empty bins carry no resonance: fit the rest in the log domain
    use = (f > 0.0) & (p > 0.0)
    f, p = f[use], p[use]
    if f.size < MIN_SAMPLES:
        raise ValueError(f"psd: too short, {f.size} positive bins above 0 Hz (at least {MIN_SAMPLES} are needed)")
    # the fit does not depend on the spectrum's units or on the frequencies' scale: the spectrum is divided by a
    # power of two (exact while it stays a normal float; the logarithm of a bin below that is taken from its
    # unscaled value), and each resonance's frequency is fitted relative to its peak bin (f / f_peak is exact
    # under a power-of-two scaling of f)
    ep = _exponent(p)
    with np.errstate(under="ignore"):
        pq = np.ldexp(p, -ep)
    normal = pq >= np.finfo(np.float64).tiny
    logp = np.log(np.where(normal, pq, 1.0)) + np.where(normal, 0.0, np.log(p) - ep * math.log(2.0))
    peaks, props = signal.find_peaks(logp, prominence=0.0)
    order = np.argsort(-props["prominences"])
    peaks, prominence = peaks[order], props["prominences"][order]
    # a peak counts when it rises PEAK_PROMINENCE above its surroundings and PEAK_HEIGHT of the tallest
    # peak above the median level (the second test drops the ripple of a noisy estimate's floor)
    level = float(np.median(pq))
    if peaks.size:
        tall = (pq[peaks] - level) >= PEAK_HEIGHT * float(np.max(pq[peaks]) - level)
        peaks = peaks[(prominence >= PEAK_PROMINENCE) & tall]
    if want is not None:
        if peaks.size < want:
            raise ValueError(f"n_modes: asked for {want} modes, the spectrum shows {peaks.size} peak(s)")
        peaks = peaks[:want]
    peaks = peaks[:12]
    if peaks.size == 0:
        raise ValueError("psd: no resonance peak stands out (no peak rises a factor 4 above its surroundings)")
    found, terms = [], []
    for k in peaks:
        # fit each resonance where it dominates (the bins above a tenth of its peak, at least 2 either side):
        # far from the peak the spectrum's slope depends on what was measured (displacement, acceleration)
        left, right = k, k
        while left > 0 and pq[left - 1] > pq[k] / 10.0 and pq[left - 1] < pq[left] * 1.5:
            left -= 1
        while right < pq.size - 1 and pq[right + 1] > pq[k] / 10.0 and pq[right + 1] < pq[right] * 1.5:
            right += 1
        # a peak is an interior bin (find_peaks), so the window has bins strictly either side of it
        left, right = max(0, min(left, k - 2)), min(pq.size - 1, max(right, k + 2))
        fk = float(f[k])
        rw, lw = f[left:right + 1] / fk, logp[left:right + 1]
        above = rw[pq[left:right + 1] > pq[k] / 2.0]
        width = max(float(above[-1] - above[0]), float(np.median(np.diff(f))) / fk)
        zeta0 = float(np.clip(width / 2.0, 1e-4, ZETA_MAX))
        # x = (log of the term at its natural frequency, log(fn / f[k]), log zeta); x0 lies inside the bounds
        x0 = np.array([logp[k], 0.0, math.log(zeta0)])
        lo = np.array([-np.inf, math.log(rw[0]), math.log(1e-5)])
        hi = np.array([np.inf, math.log(rw[-1]), math.log(0.99)])

        def residuals(x, rw=rw, lw=lw):
            return x[0] + np.log(_resonance(rw, math.exp(x[1]), math.exp(x[2]))) - lw

        x = optimize.least_squares(residuals, x0, bounds=(lo, hi), x_scale="jac", max_nfev=200).x
        zeta = math.exp(x[2])
        if zeta <= ZETA_MAX:
            fn = fk * math.exp(x[1])
            wn = 2.0 * math.pi * fn
            if not math.isfinite(wn):
                raise ValueError(f"f_hz: the resonance at {fn:g} Hz has a natural frequency 2 pi f above the "
                                 f"largest float")
            height = math.exp(x[0])
            found.append(Mode(wn, zeta, _scaled(height, ep, "psd", "a resonance's height")))
            terms.append((height, fn, zeta))
    fitted_q = np.full_like(f, level)
    with np.errstate(over="ignore", under="ignore"):
        for height, fn, zeta in terms:
            fitted_q += height * _resonance(f / fn, 1.0, zeta)
    found = _distinct(sorted(found, key=lambda m: -m.amplitude))
    if want is not None and len(found) < want:
        raise ValueError(f"n_modes: asked for {want} modes, the spectrum shows {len(found)} lightly damped "
                         f"one(s) (zeta <= {ZETA_MAX})")
    if not found:
        raise ValueError(f"psd: no lightly damped resonance (zeta <= {ZETA_MAX}) fits the peaks")
    noise_q = float(np.sqrt(np.mean((pq - fitted_q) ** 2)))
    return Modes(found, noise_q / max(float(np.std(pq)), 1e-300),
                 _scaled(noise_q, ep, "psd", "the fit's residual (rms)"), _unscaled_model(fitted_q, ep))


#: A number as the CSV reader takes it: decimal point, optional exponent; inf and nan by name (then refused as
#: not finite, with their line).
_NUMBER = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|[-+]?(?:inf|infinity|nan)",
                     re.IGNORECASE)
#: A number written with a decimal comma (``1,5``, ``-0,25e-3``).
_DECIMAL_COMMA = re.compile(r"[-+]?(?:[0-9]+,[0-9]*|,[0-9]+)(?:[eE][-+]?[0-9]+)?")
#: The same with digits either side (blank-separated ``1,5 2,5``, where ``1, 5,`` is commas and blanks).
_DECIMAL_COMMA_BETWEEN_DIGITS = re.compile(r"[-+]?[0-9]+,[0-9]+(?:[eE][-+]?[0-9]+)?")
_INTEGER = re.compile(r"[-+]?[0-9]+")
_QUOTED = re.compile(r'("[^"]*")')
#: The longest line read_csv reads, characters: a line of samples holds a few numbers (a longer one is no record)
MAX_LINE = 1 << 20
#: Blanks other than tabs at either end of a line.
_EDGE_BLANKS = re.compile(r"^[^\S\t]+|[^\S\t]+$")
#: Excel's separator directive on a file's first line (``sep=;``).
_SEP_DIRECTIVE = re.compile(r"sep=.?")


class _DecimalComma(Exception):
    pass


#: The most characters of a bad line (or field) a read_csv message repeats: a 1 MB line is not echoed whole.
SHOWN = 60


def _shown(text: str) -> str:
    """``repr`` of ``text``'s first :data:`SHOWN` characters, and ``...`` when it has more."""
    return repr(text[:SHOWN]) + ("..." if len(text) > SHOWN else "")


def _decode_error(fd: int) -> tuple[int, int, int] | None:
    """(line number, byte offset, byte) of the first byte of file ``fd`` that is not UTF-8, or None.

    Read with ``os.pread`` from the start (the text reader's own position is left alone), one block at a time;
    lines are counted as read_csv counts them (``str.splitlines``: LF, CR, CRLF and the other line ends), so a
    CRLF cut by a block boundary is one line end.
    """
    offset, carry, tail, lines = 0, b"", "", 0  # file offset of carry; undecoded bytes; the line so far; lines
    while True:
        block = os.pread(fd, 1 << 16, offset + len(carry))
        data, final = carry + block, not block
        try:
            text, used = codecs.utf_8_decode(data, "strict", final)
        except UnicodeDecodeError as exc:
            before = tail + data[: exc.start].decode("utf-8")
            return lines + len((before + "x").splitlines()), offset + exc.start, data[exc.start]
        if final:
            return None
        parts = (tail + text).splitlines(keepends=True)
        tail = parts.pop() if parts else ""  # the last line may go on (or its CR be a CRLF's) in the next block
        lines += len(parts)
        carry, offset = data[used:], offset + used


def _fields(line: str) -> tuple[list[str], bool]:
    """The fields of one line (double quotes removed) and whether its separators were commas.

    A line with a semicolon or a tab outside quotes is separated by those: by semicolons if it has one, else by
    tabs; a comma in a field is then a decimal comma. Otherwise commas separate, or blanks alone when there is
    no comma outside quotes. Each field is one value: blanks around it are dropped and runs of blanks inside
    one separate values (``0.5 1.0,2.0`` is three), but two separators with nothing between them (``0.0,,1.0``)
    are an empty field, returned as ``""``; one separator ending the line (``0, 5,``) ends it and makes no
    field. Blank separated lines count a run of blanks as one separator. Raises _DecimalComma for a field
    written with a decimal comma: a quoted or semicolon/tab separated ``1,5``, blank separated ``1,5 2,5``, or
    a comma-separated line of integers where a field after a comma has a leading zero (``0,001`` is no pair of
    integers a program writes).
    """
    parts = _QUOTED.split(line) if '"' in line else [line]
    outside = "".join(parts[0::2])
    by_comma = ";" not in outside and "\t" not in outside
    primary = ("," if "," in outside else None) if by_comma else (";" if ";" in outside else "\t")
    cells: list[list[tuple[bool, str]]] = [[]]  # the line cut at its separators: (quoted, text) pieces each
    for i, part in enumerate(parts):
        if i % 2:  # a quoted field: one field, whatever it holds
            cells[-1].append((True, part[1:-1]))
            continue
        if by_comma and "," in part:
            blanks = part.split()
            if len(blanks) > 1 and all(_DECIMAL_COMMA_BETWEEN_DIGITS.fullmatch(b) for b in blanks):
                raise _DecimalComma(blanks[0])
        pieces = part.split(primary) if primary else [part]
        cells[-1].append((False, pieces[0]))
        cells += [[(False, q)] for q in pieces[1:]]
    if len(cells) > 1 and all(not quoted and not text.strip() for quoted, text in cells[-1]):
        cells.pop()  # a separator ending the line
    fields: list[str] = []
    for cell in cells:
        values = []
        for quoted, text in cell:
            if quoted:
                text = text.strip()
                if "," in text and _DECIMAL_COMMA.fullmatch(text):
                    raise _DecimalComma(text)
                values.append(text)
            else:
                values += text.split()
        fields += values if values else [""]
    if not by_comma and "," in outside:
        for x in fields:
            if _DECIMAL_COMMA.fullmatch(x):
                raise _DecimalComma(x)
    if by_comma and len(fields) > 1 and not any(c in outside for c in ".eEnN") and all(
            _INTEGER.fullmatch(x) for x in fields) and any(
            len(x.lstrip("+-")) > 1 and x.lstrip("+-")[0] == "0" for x in fields[1:]):
        raise _DecimalComma(",".join(fields[:2]))
    return fields, by_comma


def _open_regular(name: str, where: str):
    """``name`` opened as UTF-8 text (a byte-order mark skipped), or a ValueError starting ``where``: missing,
    unreadable, or not a regular file (a FIFO, device or directory, which could block or never end). Opened
    without blocking (O_NONBLOCK: a FIFO with no writer) and checked on the open file itself."""
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        raise ValueError(f"{where}: no such file") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"{where}: cannot be read ({exc.__class__.__name__}: {exc})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else
                    "a character device" if stat.S_ISCHR(mode) else "a block device" if stat.S_ISBLK(mode) else
                    "a socket" if stat.S_ISSOCK(mode) else "not a file")
            raise ValueError(f"{where}: not a regular file ({kind}); give the record's CSV file")
        return open(fd, encoding="utf-8-sig", newline=None)
    except BaseException:
        os.close(fd)
        raise


def read_csv(path, dt: float | None = None) -> tuple[np.ndarray, float]:
    """``(y, dt)`` from a CSV file of samples.

    Two columns are ``t, y`` (time in s, uniformly sampled: ``dt`` is read from it and must not be given); one
    column is ``y`` alone and needs ``dt``. The dialects spreadsheets and loggers write are read:

    - UTF-8, with or without a byte-order mark; any line ending (LF, CRLF, CR); blank lines anywhere.
    - Comma, semicolon, tab or blank separated; fields may be double-quoted (``"0.5","1.25"``). With commas,
      semicolons or tabs every field holds a number: an empty one (``0.0,,1.0``, a column left blank) is an
      error naming its line and column, while one separator ending a line (``0, 5,``) is allowed. In a blank
      separated file a run of blanks is one separator.
    - One header line: the first line, when none of its fields is a number, is skipped (names such as
      ``t,y``); any later line that is not numbers is an error with its line number. Excel's separator
      directive (a first line ``sep=;``) may precede it.
    - ``#`` starts a comment, to the end of the line.
    - Numbers take a decimal point. A decimal comma (``0,5``: quoted, in a semicolon- or tab-separated file,
      blank separated, or comma separated with a leading zero after the comma as in ``0,001``) is refused,
      saying so: convert the file to decimal points (a comma-separated line of integers such as ``1,5`` cannot be
      told from two columns and is read as two).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (UTF-8): a regular file (a FIFO, device or directory is refused, not waited on), read line
        by line, each at most :data:`MAX_LINE` characters.
    dt : float, optional
        Sample period, s, > 0: required for a one-column file, not allowed for a two-column one.

    Returns
    -------
    y : ndarray, shape (n,)
        The samples (the second column of a two-column file).
    dt : float
        Sample period, s: ``dt`` as given, or the time column's span over ``n - 1``.

    Raises
    ------
    TypeError
        ``path`` not a file name (str, bytes or os.PathLike), or ``dt`` not a number.
    ValueError
        Starting ``path: FILE:`` (missing, unreadable or not a regular file, a line too long, no samples, not
        numbers, an empty field with its line and column, a decimal comma, wrong column count, non-finite value
        with its line, too short or non-uniform time), or ``dt:`` (missing, not allowed, or not > 0).
    """
    try:
        name = os.fsdecode(os.fspath(path))
    except TypeError:
        raise TypeError(f"path: expected a file name (str or os.PathLike), got {type(path).__name__}") from None
    where = f"path: {name}"
    fh = _open_regular(name, where)
    rows = []
    seen_line = False  # a header may only be the first line that is not blank or a comment
    integers_only = True  # every field so far a comma-separated integer (a decimal comma cannot be ruled out)
    number = 0
    with fh:
        # line by line, each at most MAX_LINE characters: a huge or endless file is refused at its first bad
        # line, not read whole first
        while True:
            try:
                chunk = fh.readline(MAX_LINE + 1)  # one more: a line of MAX_LINE characters ends at EOF or "\n"
            except UnicodeDecodeError as exc:
                # the reader's message gives a position in its own buffer: find the byte in the file instead
                found = _decode_error(fh.fileno())
                if found is None:  # pragma: no cover - the reader found one, so the file holds one
                    raise ValueError(f"{where}: cannot be read (not UTF-8 text: {exc.reason})") from None
                line, offset, byte = found
                raise ValueError(f"{where}: line {line}: cannot be read (not UTF-8 text: byte 0x{byte:02x} at byte "
                                 f"offset {offset} of the file); save it as UTF-8") from None
            except (OSError, ValueError) as exc:
                raise ValueError(f"{where}: cannot be read ({exc.__class__.__name__}: {exc})") from None
            if not chunk:
                break
            if len(chunk) > MAX_LINE and chunk[-1] != "\n":
                raise ValueError(f"{where}: line {number + 1}: longer than {MAX_LINE} characters (no record of "
                                 "samples; is it a text file of numbers?)")
            for raw in chunk.splitlines():  # also the line ends universal newlines leave (FF, U+2028)
                number += 1
                line = raw.split("#", 1)[0].strip()
                if not line:
                    continue
                first, seen_line = not seen_line, True
                if first and _SEP_DIRECTIVE.fullmatch(line):
                    seen_line = False  # the header may follow the directive
                    continue
                body = raw.split("#", 1)[0]
                if "\t" in body.rstrip():
                    # tab separated: tabs at the line's ends are separators too (an empty first column), blanks
                    # are not
                    line = _EDGE_BLANKS.sub("", body)
                try:
                    fields, by_comma = _fields(line)
                except _DecimalComma as exc:
                    raise ValueError(f"{where}: line {number}: {_shown(str(exc))} has a decimal comma; write the "
                                     f"numbers with a decimal point (0.5, not 0,5)") from None
                numeric = [bool(_NUMBER.fullmatch(x)) for x in fields]
                if not all(numeric):
                    if first and not any(numeric):
                        continue  # the header
                    if "" in fields:
                        raise ValueError(f"{where}: line {number}, column {fields.index('') + 1}: empty field in "
                                         f"{_shown(line)} (every column needs a number on every line)")
                    raise ValueError(f"{where}: line {number}: not a number in {_shown(line)}")
                values = [float(x) for x in fields]
                integers_only = integers_only and by_comma and not any(c in line for c in ".eEnN") and all(
                    _INTEGER.fullmatch(x) for x in fields)
                if not all(math.isfinite(x) for x in values):
                    raise ValueError(f"{where}: line {number}: must be finite, got {_shown(line)}")
                if rows and len(values) != len(rows[0][1]):
                    raise ValueError(f"{where}: line {number}: {len(values)} columns, the first row has "
                                     f"{len(rows[0][1])}" + _comma_hint(integers_only))
                rows.append((number, values))
    if not rows:
        raise ValueError(f"{where}: no samples in the file")
    data = np.array([r[1] for r in rows])
    if data.shape[1] == 1:
        if dt is None:
            raise ValueError(f"dt: a one-column file ({name}) needs the sample period, --dt")
        return data[:, 0], v.positive(dt, "dt")
    if data.shape[1] != 2:
        raise ValueError(f"{where}: expected 1 column (y, with --dt) or 2 columns (t, y), got "
                         f"{data.shape[1]}" + _comma_hint(integers_only))
    if dt is not None:
        raise ValueError(f"dt: {name} has a time column; give no --dt")
    t = data[:, 0]
    if t.size < 2:
        raise ValueError(f"{where}: too short, {t.size} sample(s)")
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.diff(t)
    if not np.all(np.isfinite(steps)):
        raise ValueError(f"{where}: the time column's steps exceed the largest float")
    step = float(np.sort(steps)[steps.size // 2])  # a median that averages nothing (no overflow)
    if not step > 0.0 or np.max(np.abs(steps - step)) > 1e-3 * step:
        raise ValueError(f"{where}: the time column must ascend uniformly (steps from {np.min(steps):g} "
                         f"to {np.max(steps):g} s)" + _comma_hint(integers_only))
    # the sample period from the whole span (the column's rounding averages out); halves, should the span
    # exceed the largest float
    with np.errstate(over="ignore"):
        span = float(t[-1] - t[0])
    if not math.isfinite(span):
        return data[:, 1], 2.0 * ((float(t[-1]) / 2.0 - float(t[0]) / 2.0) / (t.size - 1))
    return data[:, 1], span / (t.size - 1)


def _comma_hint(integers_only: bool) -> str:
    return (" (every field is an integer: if the file writes decimal commas, as in 1,5, write decimal points)"
            if integers_only else "")
