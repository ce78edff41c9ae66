"""Impulse-train command shapers (Jalili & Olgac 1998, sec. 2.2; Singh & Vadali 1993; Singhose et al.): the
:class:`Shaper` and its designs, published as :mod:`flexctl.shaping` (import them from there).

A shaper is a train of impulses ``A_i`` at times ``t_i`` with ``sum A_i = 1``; the shaped command is
``x_dm(t) = sum_i A_i x_d(t - t_i)`` (Jalili & Olgac (1998) eq. 7). Frequencies are natural frequencies in rad/s,
``zeta`` the damping ratio in [0, 1).

Designs
-------
* ``zv``, ``zvd``, ``zvdd``, ``zvddd`` and ``zv_n``: the zero-vibration family, ``(1 + K z)^n / (1 + K)^n``
  with impulses half a damped period apart. Singh & Vadali (1993) show that a proportional-plus-multiple-delay (PPMD)
  controller with ``n`` delay blocks is exactly ``ZV^n``.
* ``mzv``: the modified ZV of Singhose, Derezinski & Singer, "Extra-insensitive input shapers for
  controlling flexible spacecraft", J. Guidance, Control, and Dynamics 19(2), 1996: three impulses at
  damped phases 0, 3*pi/4 and 3*pi/2 whose (damping-weighted) vectors close to zero.
* ``ei``, ``ei2``, ``ei3``: the one-, two- and three-hump extra-insensitive shapers of Singhose, Seering &
  Singer, "Residual vibration reduction using vector diagrams to generate shaping inputs", ASME J.
  Mechanical Design 116, 1994, and Singhose, Porter, Tuttle & Singer, "Vibration reduction using
  multi-hump input shapers", ASME J. Dyn. Syst. Meas. Control 119, 1997. Each hump of the residual
  vibration curve rises exactly to ``vtol`` (with zero slope) and the curve touches zero between and
  beside the humps. Undamped, the designs have the closed forms of those papers (checked in the tests);
  with damping they are found by solving the same defining equations (Newton, continued from zeta = 0).
  Solutions exist for light to moderate damping (all three for zeta <= 0.2 at 0.02 <= vtol <= 0.1, tested);
  beyond that the curves lose their outer zeros and a ValueError naming zeta (or vtol) is raised.
* ``custom`` and ``convolve`` (several modes: the product of the shapers' transforms).

Robustness
----------
``residual_vibration`` is the percentage-vibration curve of Singer & Seering and Singhose et al. (1994),
``V = exp(-zeta w t_last) |sum_i A_i exp(zeta w t_i) exp(1j w_d t_i)|``: the amplitude a mode ``(w, zeta)`` is
left with after the last impulse, relative to that of an unshaped step applied at that moment (1.0 = unshaped).
It follows from superposing the impulses' damped sinusoids, each ``A_i exp(-zeta w (t - t_i)) sin(w_d (t - t_i))``:
at ``t >= t_last`` their sum is one sinusoid whose amplitude is the modulus above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from . import _validate as v

__all__ = [
    "Shaper",
    "zv",
    "zvd",
    "zvdd",
    "zvddd",
    "zv_n",
    "mzv",
    "ei",
    "ei2",
    "ei3",
    "custom",
    "convolve",
    "residual_vibration",
    "insensitivity",
    "MERGE_TOLERANCE",
]

#: Impulses closer than this, relative to the train's duration (the time of its last impulse after the first),
#: are one impulse. Purely relative, so that a design's own impulses (a fixed fraction of its period apart) never
#: merge at any frequency: an absolute floor (1e-10 s) merged both impulses of ``zv(3.2e10)`` into a pass-through.
MERGE_TOLERANCE = 1e-10


@dataclass(frozen=True, eq=False)
class Shaper:
    """An immutable impulse train.

    Parameters
    ----------
    amplitudes : array_like
        Impulse amplitudes; normalised so that they sum to 1.
    times : array_like
        Impulse times in s, starting anywhere >= 0 and ascending; shifted so that the first is 0.
    name : str, optional
        A label (``"zv"``, ``"ei"``, ...).

    Attributes
    ----------
    amplitudes, times : numpy.ndarray
        Read-only float64 arrays; amplitudes sum to 1, times start at 0 and ascend, coincident impulses
        merged.
    """

    amplitudes: np.ndarray
    times: np.ndarray
    name: str = "custom"

    def __post_init__(self) -> None:
        a = v.vector(self.amplitudes, "amplitudes")
        t = v.vector(self.times, "times")
        if a.size == 0:
            raise ValueError("amplitudes: at least one impulse is required")
        if t.size != a.size:
            raise ValueError(f"times: expected {a.size} values (one per amplitude), got {t.size}")
        if np.any(t < 0.0):
            raise ValueError("times: must be >= 0")
        if np.any(np.diff(t) < 0.0):
            raise ValueError("times: must be ascending")
        with np.errstate(over="ignore", invalid="ignore"):
            total = float(np.sum(a))
        if not math.isfinite(total) and np.all(np.isfinite(a)):
            # finite amplitudes whose sum overflows ([1e308, 1e308]): normalise them scaled by a power of two
            # (exact), so the shaper is the one of the same amplitudes in smaller units
            a = np.ldexp(a, -int(np.frexp(np.max(np.abs(a)))[1]))
            total = float(np.sum(a))
        if not math.isfinite(total) or total == 0.0:
            raise ValueError("amplitudes: must sum to a finite non-zero value")
        a, t = _merge(a / total, t - t[0])
        a.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    @property
    def duration(self) -> float:
        """Time of the last impulse, s."""
        return float(self.times[-1])

    def __len__(self) -> int:
        return int(self.amplitudes.size)

    def __repr__(self) -> str:
        return f"Shaper(name={self.name!r}, amplitudes={self.amplitudes.tolist()}, times={self.times.tolist()})"


def _merge(a: np.ndarray, t: np.ndarray, tol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Merge impulses whose (sorted, from 0) times coincide within ``tol`` (default MERGE_TOLERANCE times the
    last time).

    Greedy from the first impulse: each kept time absorbs the following ones up to ``tol`` after it, so the kept
    times are more than ``tol`` apart. Their number is then the largest count of given times that are pairwise
    more than ``tol`` apart (the greedy choice of interval scheduling is optimal), which cannot decrease when
    times are added: :func:`_convolved` relies on it to stop early.
    """
    if tol is None:
        tol = MERGE_TOLERANCE * float(t[-1])
    out_a = [a[0]]
    out_t = [t[0]]
    for ai, ti in zip(a[1:], t[1:]):
        if ti - out_t[-1] <= tol:
            out_a[-1] += ai
        else:
            out_a.append(ai)
            out_t.append(ti)
    return np.array(out_a), np.array(out_t)


def _mode(wn, zeta) -> tuple[float, float, float]:
    """(wd, K, half damped period) for a validated mode."""
    wn = v.positive(wn, "wn")
    zeta = v.damping(zeta)
    root = math.sqrt(1.0 - zeta * zeta)
    wd = wn * root
    return wd, math.exp(-zeta * math.pi / root), math.pi / wd


def _finite_times(times: np.ndarray, wn: float) -> np.ndarray:
    """``times`` if all finite, else a ValueError naming ``wn``: so low a frequency that its period overflows."""
    with np.errstate(over="ignore", invalid="ignore"):
        times = np.asarray(times, dtype=np.float64)
        ok = bool(np.all(np.isfinite(times)))
    if not ok:
        raise ValueError(f"wn: {wn!r} rad/s is too low: the design's impulse times (a few periods 2 pi / wn) "
                         "exceed the largest float")
    return times


def zv_n(wn: float, zeta: float = 0.0, n: int = 1) -> Shaper:
    """ZV^n: ``n + 1`` impulses, binomial in ``K``, half a damped period apart.

    ``n = 1`` is ZV, 2 ZVD, 3 ZVDD, 4 ZVDDD. Singh & Vadali (1993): a PPMD controller with ``n`` delay blocks
    ``((1 + K exp(-s dT)) / (1 + K))^n`` is this shaper.

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.
    n : int, optional
        Number of ZV factors, >= 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    n = v.integer(n, "n", 1)
    if n > 200:
        raise ValueError(f"n: at most 200 delay blocks (binomial amplitudes overflow beyond), got {n}")
    _, big_k, half = _mode(wn, zeta)
    i = np.arange(n + 1)
    binom = np.array([math.comb(n, int(j)) for j in i], dtype=float)
    amps = binom * big_k**i / (1.0 + big_k) ** n
    names = {1: "zv", 2: "zvd", 3: "zvdd", 4: "zvddd"}
    with np.errstate(over="ignore", invalid="ignore"):
        times = i * half
    return Shaper(amps, _finite_times(times, wn), names.get(n, f"zv^{n}"))


def zv(wn: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration shaper: ``[1, K] / (1 + K)`` at ``[0, pi / wd]``.

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return zv_n(wn, zeta, 1)


def zvd(wn: float, zeta: float = 0.0) -> Shaper:
    """Zero vibration and derivative: ``[1, 2K, K^2] / (1 + K)^2``.

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return zv_n(wn, zeta, 2)


def zvdd(wn: float, zeta: float = 0.0) -> Shaper:
    """ZVDD: ``(1 + K z)^3 / (1 + K)^3``.

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return zv_n(wn, zeta, 3)


def zvddd(wn: float, zeta: float = 0.0) -> Shaper:
    """ZVDDD: ``(1 + K z)^4 / (1 + K)^4``.

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return zv_n(wn, zeta, 4)


def mzv(wn: float, zeta: float = 0.0) -> Shaper:
    """Modified ZV (Singhose, Derezinski & Singer 1996).

    Impulses at damped phases 0, 3*pi/4, 3*pi/2 (times 0, 3 T_d / 8, 3 T_d / 4 with T_d = 2 pi / wd).
    Undamped, the vectors close when the amplitudes are ``[1, sqrt 2, 1] / (2 + sqrt 2)``; damping is
    absorbed by weighting each impulse with ``exp(-zeta wn t_i)``, i.e. ``K^(phase / pi)``. Duration
    0.75 T_d (ZV 0.5 T_d, ZVD 1.0 T_d).

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    _, big_k, half = _mode(wn, zeta)
    phase = np.array([0.0, 0.75, 1.5])  # in units of pi
    amps = np.array([1.0, math.sqrt(2.0), 1.0]) * big_k**phase
    with np.errstate(over="ignore", invalid="ignore"):
        times = phase * half
    return Shaper(amps, _finite_times(times, wn), "mzv")


# --- extra-insensitive shapers ------------------------------------------------------------------


def _ei_closed_form(humps: int, vtol: float) -> np.ndarray:
    """Undamped EI amplitudes (Singhose et al. 1994, 1997), impulses half a period apart."""
    if humps == 1:
        a = [(1 + vtol) / 4, (1 - vtol) / 2, (1 + vtol) / 4]
    elif humps == 2:
        # x = (vtol^2 (sqrt(1 - vtol^2) + 1))^(1/3) and a1 = (3 x^2 + 2 x + 3 vtol^2) / (16 x), written so that
        # neither underflows for a tiny vtol (vtol^2 is 0 below 1e-162; x stays a normal float down to 5e-324)
        x = vtol ** (2.0 / 3.0) * (math.sqrt(1 - vtol * vtol) + 1) ** (1.0 / 3.0)
        a1 = (3 * x + 2 + 3 * vtol * (vtol / x)) / 16
        a = [a1, 0.5 - a1, 0.5 - a1, a1]
    else:
        a1 = (1 + 3 * vtol + 2 * math.sqrt(2 * vtol * (vtol + 1))) / 16
        a2 = (1 - vtol) / 4
        a = [a1, a2, 1 - 2 * (a1 + a2), a2, a1]
    return np.array(a)


def _cs(amps, times, r, zeta):
    """C, S and their r-derivatives of the residual vector at frequency ratio r (wn = 1)."""
    root = math.sqrt(1.0 - zeta * zeta)
    e = amps * np.exp(zeta * r * times)
    c, s = np.cos(root * r * times), np.sin(root * r * times)
    big_c, big_s = float(e @ c), float(e @ s)
    dc = float((e * times) @ (zeta * c - root * s))
    ds = float((e * times) @ (zeta * s + root * c))
    return big_c, big_s, dc, ds


def _ei_design(humps: int, zeta: float, vtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Solve the multi-hump EI equations at wn = 1.

    Unknowns: amplitudes A_1..A_{n-1} (A_n = 1 - sum), times t_2..t_n (t_1 = 0), the free hump
    frequencies and the zero frequencies. Equations: at each hump V = vtol and dV/dr = 0; at each zero
    C = S = 0. For an odd number of humps the centre hump sits at r = 1, for an even number a zero does.
    """
    n = humps + 2
    amps0 = _ei_closed_form(humps, vtol)
    times0 = np.arange(n) * math.pi
    # Locate humps and zeros of the undamped design on a grid, as initial guesses.
    r = np.linspace(0.2, 1.8, 16001)
    res = residual_vibration(Shaper(amps0, times0), r, 0.0)
    inner = np.arange(1, r.size - 1)
    peaks = inner[(res[inner] > res[inner - 1]) & (res[inner] >= res[inner + 1]) & (res[inner] < 0.5)]
    dips = inner[(res[inner] < res[inner - 1]) & (res[inner] <= res[inner + 1]) & (res[inner] < 0.5)]
    hump_r = [float(r[i]) for i in peaks]
    zero_r = [float(r[i]) for i in dips]
    # Keep the humps and zeros nearest to r = 1.
    hump_r = sorted(sorted(hump_r, key=lambda q: abs(q - 1))[:humps])
    zero_r = sorted(sorted(zero_r, key=lambda q: abs(q - 1))[: humps + 1])
    fixed_hump = humps % 2 == 1
    free_h = [q for q in hump_r if not (fixed_hump and abs(q - 1) < 1e-2)]
    free_z = [q for q in zero_r if fixed_hump or abs(q - 1) >= 1e-2]
    if len(free_h) != humps - (1 if fixed_hump else 0) or len(free_z) != humps + (1 if fixed_hump else 0):
        # the undamped curve's humps and zeros cannot be told apart: vtol too small or too large
        raise ValueError(f"vtol: no {humps}-hump EI design can be set up for vtol={vtol} "
                         "(undamped designs exist for 1e-4 <= vtol <= 0.5)")

    def unpack(x):
        a = np.empty(n)
        a[:-1] = x[: n - 1]
        a[-1] = 1.0 - np.sum(x[: n - 1])
        t = np.concatenate(([0.0], x[n - 1 : 2 * n - 2]))
        k = 2 * n - 2
        hs = x[k : k + len(free_h)]
        zs = x[k + len(free_h) :]
        return a, t, hs, zs

    def equations(x, z):
        a, t, hs, zs = unpack(x)
        out = []
        humps_at = list(hs) + ([1.0] if fixed_hump else [])
        for q in humps_at:
            c, s, dc, ds = _cs(a, t, q, z)
            decay = math.exp(-z * q * t[-1])
            out.append(decay * math.hypot(c, s) - vtol)
            out.append(decay * decay * (c * dc + s * ds - z * t[-1] * (c * c + s * s)))
        zeros_at = list(zs) + ([] if fixed_hump else [1.0])
        for q in zeros_at:
            c, s, _, _ = _cs(a, t, q, z)
            decay = math.exp(-z * q * t[-1])
            out.extend([decay * c, decay * s])
        return np.array(out)

    x = np.concatenate((amps0[:-1], times0[1:], free_h, free_z))
    steps = max(1, int(math.ceil(zeta / 0.02)))
    try:
        with np.errstate(over="raise", invalid="raise"):
            for z in np.linspace(0.0, zeta, steps + 1):
                sol = optimize.root(equations, x, args=(float(z),), method="hybr", tol=1e-14)
                x = sol.x
            err = np.max(np.abs(equations(x, zeta)))
    except (OverflowError, FloatingPointError, ValueError):
        err = math.inf  # the continuation wandered off: no design near this zeta
    a, t, _, _ = unpack(x)
    if not (err < 1e-9 and np.all(np.diff(t) > 0) and np.all(a > 0)):
        # With heavy damping the outer zeros of the curve disappear and the design ceases to exist.
        raise ValueError(f"zeta: no {humps}-hump EI design exists near zeta={zeta} for vtol={vtol} "
                         "(the defining equations have no solution; use a lower-order EI or ZVD)")
    return a, t


def _ei(wn, zeta, vtol, humps, name):
    wn = v.positive(wn, "wn")
    zeta = v.damping(zeta)
    vtol = v.open_unit(vtol, "vtol")
    a, t = _ei_design(humps, zeta, vtol)
    with np.errstate(over="ignore"):
        times = t / wn
    return Shaper(a, _finite_times(times, wn), name)


def ei(wn: float, zeta: float = 0.0, vtol: float = 0.05) -> Shaper:
    """One-hump extra-insensitive shaper: residual exactly ``vtol`` at ``wn`` (a maximum), zero either side.

    Undamped: ``[(1 + V)/4, (1 - V)/2, (1 + V)/4]`` at ``[0, T/2, T]`` (Singhose, Seering & Singer 1994).

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.
    vtol : float, optional
        Tolerated residual vibration (fraction of an unshaped step), 0 < vtol < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return _ei(wn, zeta, vtol, 1, "ei")


def ei2(wn: float, zeta: float = 0.0, vtol: float = 0.05) -> Shaper:
    """Two-hump EI: four impulses, humps of height ``vtol`` either side of a zero at ``wn`` (Singhose et al. 1997).

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.
    vtol : float, optional
        Tolerated residual vibration (fraction of an unshaped step), 0 < vtol < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return _ei(wn, zeta, vtol, 2, "ei2")


def ei3(wn: float, zeta: float = 0.0, vtol: float = 0.05) -> Shaper:
    """Three-hump EI: five impulses, three humps of height ``vtol``, the centre one at ``wn`` (Singhose et al. 1997).

    Parameters
    ----------
    wn : float
        Natural frequency of the mode, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.
    vtol : float, optional
        Tolerated residual vibration (fraction of an unshaped step), 0 < vtol < 1.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return _ei(wn, zeta, vtol, 3, "ei3")


def custom(amplitudes, times) -> Shaper:
    """A shaper from explicit impulses (normalised to unit sum; times must be >= 0 and ascending).

    Parameters
    ----------
    amplitudes : array_like
        Impulse amplitudes (any finite values with a non-zero sum).
    times : array_like
        Impulse times in s, >= 0, ascending.

    Returns
    -------
    Shaper
        Amplitudes summing to 1, times in s from 0.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    return Shaper(amplitudes, times, "custom")


def convolve(*shapers: Shaper) -> Shaper:
    """The shaper whose transform is the product of the given ones (one mode each).

    Parameters
    ----------
    *shapers : Shaper
        One or more shapers (typically one per mode).

    Returns
    -------
    Shaper
        All sums of one impulse of each, coinciding impulses merged (after each factor, with the product's
        tolerance: the work is polynomial in the number of factors whenever the result is small); its duration
        is the sum of the durations.

    Raises
    ------
    TypeError
        An argument is not a Shaper.
    """
    if not shapers:
        raise ValueError("shapers: at least one shaper is required")
    for s in shapers:
        if not isinstance(s, Shaper):
            raise TypeError(f"shapers: expected Shaper objects, got {type(s).__name__}")
    a, t = _convolved(shapers)
    return Shaper(a, t, "*".join(s.name for s in shapers))


def _convolved(shapers, limit: int | None = None, tol: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """The impulses of the product of ``shapers`` (amplitudes, times from 0), built one factor at a time.

    After each factor the partial product is sorted and merged (:func:`_merge`) with ``tol``, by default the
    tolerance of the whole product (MERGE_TOLERANCE times its duration, the float sum of the factors' durations
    in this order, known before any impulse is built), so its size stays at most (impulses so far) x (impulses
    of the next factor) instead of the product of all the factors' counts. The count never decreases from one factor to the next:
    each factor has an impulse at 0, so the previous partial product (kept times more than the tolerance apart)
    is a subset of the next one before its merge, and :func:`_merge` keeps at least as many. Hence with
    ``limit`` the build stops, returning None, as soon as a partial product has more than ``limit`` impulses:
    the product has more. Cost: at most ``limit`` times the largest factor's count per factor.
    """
    if tol is None:
        duration = 0.0
        for s in shapers:
            duration += s.duration  # the largest time of the sums below, in the same order of additions
        tol = MERGE_TOLERANCE * duration
    a = np.array([1.0])
    t = np.array([0.0])
    for s in shapers:
        a = np.outer(a, s.amplitudes).ravel()
        t = np.add.outer(t, s.times).ravel()
        order = np.argsort(t, kind="stable")
        a, t = _merge(a[order], t[order], tol)
        if limit is not None and t.size > limit:
            return None
    return a, t


def residual_vibration(shaper: Shaper, wn, zeta: float = 0.0) -> np.ndarray:
    """Residual vibration of ``shaper`` on a mode ``(wn, zeta)`` as a fraction of an unshaped step.

    ``V = exp(-zeta w t_last) sqrt(C^2 + S^2)`` with ``C, S = sum A_i exp(zeta w t_i) (cos, sin)(w_d t_i)``
    (the percentage vibration of Singhose et al. 1994). Vectorised over ``wn`` (any shape); returns float64 of
    that shape.

    Parameters
    ----------
    shaper : Shaper
        The impulse train.
    wn : float or array_like
        Natural frequencies, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    numpy.ndarray
        Residual vibration, float64 of the shape of ``wn`` (1.0 = unshaped).

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    if not isinstance(shaper, Shaper):
        raise TypeError(f"shaper: expected a Shaper, got {type(shaper).__name__}")
    w = v.frequencies(wn, "wn")
    zeta = v.damping(zeta)
    wd = w * math.sqrt(1.0 - zeta * zeta)
    t = shaper.times
    ww = w[..., None]
    decay = np.exp(-zeta * ww * (t[-1] - t))  # exp(zeta w t_i) exp(-zeta w t_last), no overflow
    c = np.sum(shaper.amplitudes * decay * np.cos(wd[..., None] * t), axis=-1)
    s = np.sum(shaper.amplitudes * decay * np.sin(wd[..., None] * t), axis=-1)
    return np.hypot(c, s)


def insensitivity(shaper: Shaper, wn: float, zeta: float = 0.0, level: float = 0.05) -> tuple[float, float]:
    """Band of frequency ratios around 1 where the residual vibration stays ``<= level``.

    Returns ``(low, high)`` as ratios of ``wn``: the contiguous interval containing 1 on which
    ``residual_vibration(shaper, r * wn, zeta) <= level``. ``(nan, nan)`` if the residual at ``wn`` itself
    exceeds ``level``; ``high`` is ``inf`` if the band reaches beyond 10 ``wn``. The width
    ``high - low`` is the usual insensitivity figure.

    Parameters
    ----------
    shaper : Shaper
        The impulse train.
    wn : float
        The design frequency, rad/s, > 0.
    zeta : float, optional
        Damping ratio, 0 <= zeta < 1.
    level : float, optional
        Tolerated residual vibration, > 0.

    Returns
    -------
    (float, float)
        ``(low, high)``, ratios of ``wn``.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name.
    """
    if not isinstance(shaper, Shaper):
        raise TypeError(f"shaper: expected a Shaper, got {type(shaper).__name__}")
    wn = v.positive(wn, "wn")
    zeta = v.damping(zeta)
    level = v.open_unit(level, "level")
    slack = level * (1.0 + 1e-9) + 1e-12
    # the residual depends on the products w t only: scan the shaper with its times in units of 1 / wn at ratios
    # r, so that r wn (up to 10 wn) never overflows for a wn near the largest float
    with np.errstate(over="ignore"):
        unit_times = shaper.times * wn
    if np.all(np.isfinite(unit_times)):
        shaper, wn = Shaper(shaper.amplitudes, unit_times, shaper.name), 1.0

    def excess(r: float) -> float:
        return float(residual_vibration(shaper, r * wn, zeta)) - slack

    if excess(1.0) > 0.0:
        return (math.nan, math.nan)
    step = 1e-3

    def edge(direction: int, limit: float) -> float:
        r = 1.0
        while True:
            nxt = r + direction * step
            if (direction > 0 and nxt > limit) or (direction < 0 and nxt <= limit):
                return math.inf if direction > 0 else limit
            if excess(nxt) > 0.0:
                return optimize.brentq(excess, min(r, nxt), max(r, nxt), xtol=1e-12)
            r = nxt

    return (edge(-1, 0.0), edge(+1, 10.0))
