"""Lightly damped modes from measurements: a time response (free decay or step) or a spectrum.

Time series (:func:`modes`)
    The record is modelled as an offset plus damped sinusoids and slow exponentials,
    ``y_k = c + sum_i exp(-zeta_i wn_i t_k) (a_i cos(wd_i t_k) + b_i sin(wd_i t_k)) + ...``, ``t_k = k dt``.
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
Bad data raise ValueError naming the input (``y``, ``dt``, ``f_hz``, ``psd``, ``n_modes``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, signal

from . import _validate as v

__all__ = ["Mode", "Modes", "modes", "modes_from_psd", "psd", "read_csv", "MIN_SAMPLES", "ZETA_MAX"]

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
        The fitted model at the data's samples (time series) or frequencies (spectrum).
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


def _record(y, name: str) -> np.ndarray:
    a = v.real_array(y, name)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = int(np.argmax(~np.isfinite(a)))
        raise ValueError(f"{name}: must be finite (sample {bad} is {a[bad]})")
    if a.size < MIN_SAMPLES:
        raise ValueError(f"{name}: too short, {a.size} samples (at least {MIN_SAMPLES} are needed)")
    spread = float(np.ptp(a))
    if not spread > 1e-12 * max(1.0, float(np.max(np.abs(a)))):
        raise ValueError(f"{name}: is constant (nothing vibrates in it)")
    return a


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


def _candidates(yn: np.ndarray, dt: float, order: int | None):
    """Starting (wn, zeta) of the oscillatory poles and the rates of the real ones, from ERA passes.

    A Hankel matrix of at most _HANKEL_ROWS rows spans only rows * dt: slow modes of a finely sampled record
    need a coarser look. Pass p uses block means over ``stride`` samples (a block mean of ``z^k`` is ``z^k``
    times a constant, so the poles stay ``z^stride`` exactly) and keeps the poles it resolves well,
    ``wn dt stride <= pi / 2`` (pass 1: up to Nyquist). A mode seen by several passes is taken from the
    coarsest.
    """
    strides = [1]
    while yn.size // (strides[-1] * 8) >= 3 * _HANKEL_ROWS:
        strides.append(strides[-1] * 8)
    wn_all, zeta_all, rates = [], [], np.zeros(0)
    for stride in reversed(strides):
        m = yn.size // stride
        blocks = yn[: m * stride].reshape(m, stride).mean(axis=1)
        z = _era_poles(blocks, order)
        step = dt * stride
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.log(z.astype(complex)) / step
        s = s[np.isfinite(s)]
        osc = s[(s.imag > 0.0) & (np.abs(s) > 0.0)]
        top = math.pi if stride == 1 else math.pi / 2
        for p in osc:
            wn = abs(p)
            if wn * step <= top and all(abs(wn - w) > 0.02 * w for w in wn_all):
                wn_all.append(wn)
                zeta_all.append(float(np.clip(-p.real / wn, 1e-4, 0.95)))
        if stride == 1:
            # slow real poles (a step's approach to its final value, drift), kept so that they do not bias
            # the modes
            real = s[(np.abs(s.imag) < 1e-9) & (s.real < 0.0)]
            rates = np.sort(-real.real)[:2]
    return np.array(wn_all), np.array(zeta_all), rates


def _basis(params: np.ndarray, n_osc: int, n_real: int, t: np.ndarray) -> np.ndarray:
    """Columns: 1, then per oscillatory mode e cos, e sin, then per real pole exp(-rate t)."""
    cols = [np.ones_like(t)]
    for i in range(n_osc):
        wn, zeta = params[2 * i], params[2 * i + 1]
        e = np.exp(-zeta * wn * t)
        wd = wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))
        cols += [e * np.cos(wd * t), e * np.sin(wd * t)]
    for j in range(n_real):
        cols.append(np.exp(-params[2 * n_osc + j] * t))
    return np.column_stack(cols)


def _linear_fit(params, n_osc, n_real, t, y):
    """Variable projection: the amplitudes are linear, solved for every set of poles."""
    basis = _basis(params, n_osc, n_real, t)
    coef = linalg.lstsq(basis, y, lapack_driver="gelsy", check_finite=False)[0]
    return coef, basis @ coef


def _energies(params, n_osc, n_real, t, y) -> np.ndarray:
    """Energy (sum of squares over the record) of each oscillatory term of the linear fit."""
    coef, _ = _linear_fit(params, n_osc, n_real, t, y)
    basis = _basis(params, n_osc, 0, t)
    return np.array([float(np.sum((basis[:, 1 + 2 * i: 3 + 2 * i] @ coef[1 + 2 * i: 3 + 2 * i]) ** 2))
                     for i in range(n_osc)])


def modes(y, dt: float, n_modes: int | None = None) -> Modes:
    """Lightly damped modes of a measured free decay or step response.

    Parameters
    ----------
    y : array_like, shape (n,)
        The response sampled every ``dt`` (at least ``MIN_SAMPLES`` finite samples, not constant). A step
        response's final value and any slow drift are fitted as an offset and real exponentials, not reported.
    dt : float
        Sample period, s.
    n_modes : int, optional
        How many modes to return (the strongest). By default every mode whose energy in the record is well
        above the noise's (``DETECTION``) and whose damping is at most ``ZETA_MAX``.

    Returns
    -------
    Modes
        Strongest (largest ``amplitude``) first; ``.nrmse`` and ``.noise_rms`` tell how well the model fits.

    Raises
    ------
    ValueError
        Naming ``y`` (too short, constant, non-finite), ``dt`` or ``n_modes`` (fewer modes found than asked).
    TypeError
        Naming ``y`` or ``n_modes`` for values that are not numbers.
    """
    y = _record(y, "y")
    dt = v.positive(dt, "dt")
    want = _n_modes(n_modes)
    n = y.size
    t = np.arange(n, dtype=np.float64) * dt
    centre = float(np.mean(y))
    scale = float(np.std(y))
    yn = (y - centre) / scale
    wn0, zeta0, rates = _candidates(yn, dt, None if want is None else 2 * want + 1)
    # lightly damped candidates only (at most 16, the least damped), then those carrying energy
    keep = np.argsort(zeta0)[: min(16, wn0.size)]
    keep = keep[zeta0[keep] <= 2 * ZETA_MAX]
    params = np.concatenate((np.column_stack((wn0[keep], zeta0[keep])).ravel(), rates))
    n_osc, n_real = keep.size, rates.size
    # refine only the candidates that carry energy at the ERA's poles (the rest fit noise)
    energy = _energies(params, n_osc, n_real, t, yn)
    sigma2 = float(np.mean((_linear_fit(params, n_osc, n_real, t, yn)[1] - yn) ** 2))
    strong = np.argsort(-energy)[: (6 if want is None else max(6, want))]
    strong = np.sort(strong[energy[strong] >= 0.25 * DETECTION * max(sigma2, 1e-30)])
    params = np.concatenate((params[:2 * n_osc].reshape(-1, 2)[strong].ravel(), rates))
    n_osc = strong.size

    # the nonlinear refinement on every k-th sample of a long record (samples of exponentials are exponentials;
    # k keeps the fastest candidate below half the reduced Nyquist frequency); the amplitudes use every sample
    fastest = float(np.max(params[: 2 * n_osc: 2])) if n_osc else 0.0
    k = max(1, min(n // _FIT_SAMPLES, int(math.pi / 2 / max(fastest * dt, 1e-300))))
    tk, yk = t[::k], yn[::k]

    def residuals(p):
        return _linear_fit(p, n_osc, n_real, tk, yk)[1] - yk

    nyq = math.pi / dt
    lo = np.concatenate((np.tile([1e-9, 0.0], n_osc), np.zeros(n_real)))
    hi = np.concatenate((np.tile([nyq, 0.99], n_osc), np.full(n_real, 10.0 / dt)))
    params = np.clip(params, lo + 1e-12, hi * (1.0 - 1e-9))
    if params.size:
        sol = optimize.least_squares(residuals, params, bounds=(lo, hi), x_scale="jac", method="trf",
                                     xtol=1e-12, ftol=1e-12, max_nfev=200)
        params = sol.x
    coef, fit = _linear_fit(params, n_osc, n_real, t, yn)
    sigma2 = float(np.mean((fit - yn) ** 2))
    energy = _energies(params, n_osc, n_real, t, yn)
    found = []
    for i in range(n_osc):
        wn, zeta = float(params[2 * i]), float(params[2 * i + 1])
        a, b = float(coef[1 + 2 * i]) * scale, float(coef[2 + 2 * i]) * scale
        if zeta > ZETA_MAX or wn >= 0.98 * nyq:
            continue
        if want is None and energy[i] < DETECTION * max(sigma2, 1e-30):
            continue
        found.append((math.hypot(a, b), Mode(wn, zeta, math.hypot(a, b), math.atan2(-b, a))))
    found.sort(key=lambda m: -m[0])
    found = _distinct([m for _, m in found])
    if want is not None:
        if len(found) < want:
            raise ValueError(f"n_modes: asked for {want} modes, the record shows {len(found)} lightly damped "
                             f"one(s) (zeta <= {ZETA_MAX})")
        found = found[:want]
    if not found:
        raise ValueError(f"y: no lightly damped mode (zeta <= {ZETA_MAX}) stands out of the noise")
    fitted = fit * scale + centre
    noise = float(np.sqrt(np.mean((y - fitted) ** 2)))
    return Modes(found, noise / max(scale, 1e-300), noise, fitted)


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
        Sample period, s, > 0.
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
        A parameter out of range; the message starts with its name.
    """
    y = _record(y, "y")
    dt = v.positive(dt, "dt")
    if nperseg is None:
        nperseg = int(min(4096, max(MIN_SAMPLES, y.size // 4)))
    nperseg = v.integer(nperseg, "nperseg", 8)
    f, p = signal.welch(y, fs=1.0 / dt, nperseg=min(nperseg, y.size), detrend="constant")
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
    p = _record(psd, "psd")
    f = v.real_array(f_hz, "f_hz")
    if f.ndim != 1 or f.size != p.size:
        raise ValueError(f"f_hz: expected {p.size} frequencies (one per psd value), got shape {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ValueError("f_hz: must be finite")
    if np.any(f < 0.0) or np.any(np.diff(f) <= 0.0):
        raise ValueError("f_hz: must be >= 0 and strictly ascending")
    if np.any(p < 0.0):
        raise ValueError("psd: must be >= 0")
    want = _n_modes(n_modes)
    # bins at 0 Hz (the mean) and empty bins carry no resonance: fit the rest in the log domain
    use = (f > 0.0) & (p > 0.0)
    f, p = f[use], p[use]
    if f.size < MIN_SAMPLES:
        raise ValueError(f"psd: too short, {f.size} positive bins above 0 Hz (at least {MIN_SAMPLES} are needed)")
    logp = np.log(p)
    peaks, props = signal.find_peaks(logp, prominence=0.0)
    order = np.argsort(-props["prominences"])
    peaks, prominence = peaks[order], props["prominences"][order]
    # a peak counts when it rises PEAK_PROMINENCE above its surroundings and PEAK_HEIGHT of the tallest
    # peak above the median level (the second test drops the ripple of a noisy estimate's floor)
    level = float(np.median(p))
    tall = (p[peaks] - level) >= PEAK_HEIGHT * float(np.max(p[peaks]) - level)
    good = (prominence >= PEAK_PROMINENCE) & tall
    peaks = peaks[good]
    if want is not None:
        if peaks.size < want:
            raise ValueError(f"n_modes: asked for {want} modes, the spectrum shows {peaks.size} peak(s)")
        peaks = peaks[:want]
    peaks = peaks[:12]
    if peaks.size == 0:
        raise ValueError("psd: no resonance peak stands out (no peak rises a factor 4 above its surroundings)")
    found = []
    for k in peaks:
        # fit each resonance where it dominates (the bins above a tenth of its peak, at least 2 either side):
        # far from the peak the spectrum's slope depends on what was measured (displacement, acceleration)
        left, right = k, k
        while left > 0 and p[left - 1] > p[k] / 10.0 and p[left - 1] < p[left] * 1.5:
            left -= 1
        while right < p.size - 1 and p[right + 1] > p[k] / 10.0 and p[right + 1] < p[right] * 1.5:
            right += 1
        left, right = max(0, min(left, k - 2)), min(p.size - 1, max(right, k + 2))
        fw, lw = f[left:right + 1], logp[left:right + 1]
        above = fw[p[left:right + 1] > p[k] / 2.0]
        width = max(float(above[-1] - above[0]), float(np.median(np.diff(f))))
        zeta0 = float(np.clip(width / (2.0 * f[k]), 1e-4, ZETA_MAX))
        x0 = np.array([logp[k], math.log(f[k]), math.log(zeta0)])
        lo = np.array([-np.inf, math.log(fw[0]), math.log(1e-5)])
        hi = np.array([np.inf, math.log(fw[-1]), math.log(0.99)])
        x0 = np.clip(x0, lo + 1e-12, hi - 1e-12)

        def residuals(x, fw=fw, lw=lw):
            return x[0] + np.log(_resonance(fw, math.exp(x[1]), math.exp(x[2]))) - lw

        x = optimize.least_squares(residuals, x0, bounds=(lo, hi), x_scale="jac", max_nfev=200).x
        zeta = math.exp(x[2])
        if zeta <= ZETA_MAX:
            found.append(Mode(2.0 * math.pi * math.exp(x[1]), zeta, math.exp(x[0])))
    fitted = np.full_like(f, float(np.median(p)))
    for m in found:
        fitted += m.amplitude * _resonance(f, m.f_hz, m.zeta)
    found = _distinct(sorted(found, key=lambda m: -m.amplitude))
    if want is not None and len(found) < want:
        raise ValueError(f"n_modes: asked for {want} modes, the spectrum shows {len(found)} lightly damped "
                         f"one(s) (zeta <= {ZETA_MAX})")
    if not found:
        raise ValueError(f"psd: no lightly damped resonance (zeta <= {ZETA_MAX}) fits the peaks")
    noise = float(np.sqrt(np.mean((p - fitted) ** 2)))
    return Modes(found, noise / max(float(np.std(p)), 1e-300), noise, fitted)


def read_csv(path, dt: float | None = None) -> tuple[np.ndarray, float]:
    """``(y, dt)`` from a CSV file of samples.

    Two columns are ``t, y`` (time in s, uniformly sampled: ``dt`` is read from it and must not be given); one
    column is ``y`` alone and needs ``dt``. Comma, semicolon, tab or blank separated; one header line of names
    is skipped; lines starting with ``#`` are comments.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (UTF-8).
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
    ValueError
        Naming the file (missing or unreadable, no samples, not numbers, wrong column count, non-finite value
        with its line, too short or non-uniform time) or ``dt`` (missing, not allowed, or not > 0).
    """
    name = str(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise ValueError(f"{name}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{name}: cannot be read ({exc.__class__.__name__}: {exc})") from None
    rows = []
    for number, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        fields = [x for x in line.replace(",", " ").replace(";", " ").split()]
        try:
            values = [float(x) for x in fields]
        except ValueError:
            if not rows and not any(_is_number(x) for x in fields):
                continue  # the header
            raise ValueError(f"{name}: line {number}: not a number in {line!r}") from None
        if not all(math.isfinite(x) for x in values):
            raise ValueError(f"{name}: line {number}: must be finite, got {line!r}")
        if rows and len(values) != len(rows[0][1]):
            raise ValueError(f"{name}: line {number}: {len(values)} columns, the first row has {len(rows[0][1])}")
        rows.append((number, values))
    if not rows:
        raise ValueError(f"{name}: no samples in the file")
    data = np.array([r[1] for r in rows])
    if data.shape[1] == 1:
        if dt is None:
            raise ValueError(f"dt: a one-column file ({name}) needs the sample period, --dt")
        return data[:, 0], v.positive(dt, "dt")
    if data.shape[1] != 2:
        raise ValueError(f"{name}: expected 1 column (y, with --dt) or 2 columns (t, y), got {data.shape[1]}")
    if dt is not None:
        raise ValueError(f"dt: {name} has a time column; give no --dt")
    t = data[:, 0]
    if t.size < 2:
        raise ValueError(f"{name}: too short, {t.size} sample(s)")
    steps = np.diff(t)
    step = float(np.median(steps))
    if not step > 0.0 or np.max(np.abs(steps - step)) > 1e-3 * step:
        raise ValueError(f"{name}: the time column must ascend uniformly (steps from {np.min(steps):g} "
                         f"to {np.max(steps):g} s)")
    # the sample period from the whole span (the column's rounding averages out)
    return data[:, 1], float(t[-1] - t[0]) / (t.size - 1)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
