"""Reference impulse-train shaper, straight from the convolution of Jalili & Olgac (1998) eq. 7 (Singer &
Seering's input shaping): y(t_k) = sum_i A_i x(t_k - t_i).

The delayed input x(t_k - t_i) is read from the full input history: with ``rounding="split"`` by linear
interpolation between the two samples around ``t_k - t_i``, with ``"nearest"`` from the nearest sample
(``floor(d + 1/2)``, ties to the longer delay). Before the first sample the history holds ``x0``. Delays within
4 machine epsilons (relative: two ulps) of a whole sample count as whole. The longest realised delay must be at
most ``CAPACITY - 1`` samples, and there are at most ``MAX_IMPULSES`` impulses (the compiled core's capacities,
so that both accept exactly the same configurations).

Storable bound: with the realised tap weights ``w_j`` and ``S = sum_j |w_j|``, an input is stored only when
``|x| <= X``, ``X`` the largest power of two ``<= DBL_MAX / (2 S)``. Any history within that bound gives
``|y| <= S X <= DBL_MAX / 2``: the output cannot overflow, so no input can make a later moderate one fault.
An input that is not storable (too large, NaN or Inf) is a fault: the last accepted input is stored in its
place and the previous output is returned (``fault`` set, ``fault_count`` incremented, saturating).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v
from .._contract import reject

_SNAP = 4.0 * np.finfo(np.float64).eps
_DBL_MAX = float(np.finfo(np.float64).max)
CAPACITY = 1 << 16  # same bound as flexctl._core.ImpulseShaper, for API parity
MAX_IMPULSES = 128  # same bound as flexctl._core.ImpulseShaper
_COUNT_MAX = 2**32 - 1

#: Config field names, in the order the checks are made (the first failure is reported).
FIELDS = ("amplitudes", "times", "count", "dt", "rounding", "y_min", "y_max")

_RULES = {
    "amplitudes": "finite, with a finite non-zero sum; normalised weights finite",
    "times": "finite, >= 0, ascending, as many as amplitudes; longest delay <= CAPACITY - 1 samples",
    "count": f"1..{MAX_IMPULSES} impulses",
    "dt": "finite, > 0",
    "rounding": "'split' or 'nearest'",
    "y_min": "finite, < y_max",
    "y_max": "finite, > y_min",
}


def _limit(value, name: str) -> float:
    """A real scalar output limit (NaN and +-inf rejected by the caller)."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    a = v.real_array(value, name)
    if a.ndim != 0:
        raise ValueError(f"{name}: expected a real number, got an array of shape {a.shape}")
    return float(a)


def _vector(value, name: str) -> np.ndarray:
    a = v.real_array(value, name)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {a.shape}")
    return a


def storable_bound(weights) -> float:
    """``X = 2^(1023 - e)`` with ``S = sum_j |w_j| = m 2^e``, ``1/2 <= m < 1``: the largest power of two
    ``<= DBL_MAX / (2 S)``. ``S`` is summed in the order given (ascending tap delay)."""
    total = 0.0
    for w in weights:
        total += abs(float(w))
    if not total > 0.0:
        return math.inf
    _, e = math.frexp(total)
    try:
        return math.ldexp(1.0, 1023 - e)
    except OverflowError:
        return math.inf


class ImpulseShaper:
    """Same API as :class:`flexctl._core.ImpulseShaper`.

    ``ImpulseShaper(shaper, dt, rounding="split")`` or ``ImpulseShaper(amplitudes, times, dt, rounding="split")``.
    """

    def __init__(self, *args, rounding: str = "split", y_min: float = -np.finfo(float).max,
                 y_max: float = np.finfo(float).max, **kw):
        if "shaper" in kw or (len(args) in (1, 2, 3) and hasattr(args[0], "amplitudes")):
            shaper = kw.pop("shaper", args[0] if args else None)
            rest = list(args[1:])
            amplitudes, times = shaper.amplitudes, shaper.times
        else:
            rest = list(args)
            amplitudes = kw.pop("amplitudes", rest.pop(0) if rest else None)
            times = kw.pop("times", rest.pop(0) if rest else None)
        dt = kw.pop("dt", rest.pop(0) if rest else None)
        if rest:
            rounding = rest.pop(0)
        if kw or rest:
            raise TypeError(f"unexpected arguments: {sorted(kw) or rest}")
        a = _vector(amplitudes, "amplitudes")
        t = _vector(times, "times")
        dt = v.real_array(dt, "dt")
        if dt.ndim != 0:
            raise ValueError(f"dt: expected a scalar, got shape {dt.shape}")
        dt = float(dt)
        if not isinstance(rounding, str):
            raise TypeError(f"rounding: expected 'split' or 'nearest', got {type(rounding).__name__}")
        rounding = str.__str__(rounding)  # the string's own value: a subclass's __str__ or __eq__ decides nothing
        y_min = _limit(y_min, "y_min")
        y_max = _limit(y_max, "y_max")

        # amplitudes
        if a.size < 1:
            raise reject("amplitudes", "OutOfRange", _RULES["amplitudes"], "at least one impulse is required")
        if not np.all(np.isfinite(a)):
            raise reject("amplitudes", "NotFinite", _RULES["amplitudes"])
        total = 0.0
        for x in a.tolist():  # in order, as a running sum (no warning on overflow)
            total += x
        if not math.isfinite(total):
            raise reject("amplitudes", "NotFinite", _RULES["amplitudes"], "their sum overflows")
        if total == 0.0:
            raise reject("amplitudes", "OutOfRange", _RULES["amplitudes"], "they sum to zero")
        amps = [x / total for x in a.tolist()]
        wsum = 0.0
        for x in amps:
            wsum += abs(x)
        if not (all(math.isfinite(x) for x in amps) and math.isfinite(wsum)):
            raise reject("amplitudes", "NotFinite", _RULES["amplitudes"], "the normalised weights overflow")
        # times
        if t.size != a.size:
            raise reject("times", "OutOfRange", _RULES["times"], "must have the same length as amplitudes")
        if not np.all(np.isfinite(t)):
            raise reject("times", "NotFinite", _RULES["times"])
        if np.any(t < 0):
            raise reject("times", "OutOfRange", _RULES["times"], "must be >= 0")
        if np.any(np.diff(t) < 0):
            raise reject("times", "NotOrdered", _RULES["times"])
        # count: len(amplitudes) from Python, so the message names the argument, as the binding does
        if a.size > MAX_IMPULSES:
            raise reject("amplitudes", "OutOfRange", _RULES["count"], f"got {a.size} impulses")
        # dt
        if not math.isfinite(dt):
            raise reject("dt", "NotFinite", _RULES["dt"])
        if not dt > 0.0:
            raise reject("dt", "OutOfRange", _RULES["dt"], f"got {dt!r}")
        # rounding
        if rounding not in ("split", "nearest", "round"):
            raise reject("rounding", "OutOfRange", _RULES["rounding"], f"got {rounding!r}")
        self.dt = dt
        self.rounding = "nearest" if rounding == "round" else rounding
        # times, derived: t_i / dt finite, and the realised delays within the capacity
        self._amps = amps
        self._delays = [float(x) / dt for x in t.tolist()]
        if not all(math.isfinite(d) for d in self._delays):
            raise reject("times", "NotFinite", _RULES["times"], "t_i / dt overflows")
        if self._delays[-1] > CAPACITY or self.delay_samples > CAPACITY - 1:
            raise reject("times", "TooLong", _RULES["times"],
                         f"the longest delay needs more than {CAPACITY - 1} samples of history")
        # limits
        if not math.isfinite(y_min):
            raise reject("y_min", "NotFinite", _RULES["y_min"])
        if not math.isfinite(y_max):
            raise reject("y_max", "NotFinite", _RULES["y_max"])
        if not y_min < y_max:
            raise reject("y_min", "NotOrdered", _RULES["y_min"])
        self.y_min, self.y_max = y_min, y_max
        self._bound = storable_bound(self.taps[1])
        self.reset()

    # -- delay realisation -------------------------------------------------------------------------
    @staticmethod
    def _whole(d: float) -> int | None:
        n = math.floor(d + 0.5)
        return n if abs(d - n) <= _SNAP * max(d, 1.0) else None

    def _delayed(self, d: float) -> float:
        """x(t_k - d dt) from the history (the newest entry is x(t_k))."""
        n = self._whole(d)
        if n is None and self.rounding == "nearest":
            n = math.floor(d + 0.5)
        if n is not None:
            return self._x(n)
        lo = math.floor(d)
        frac = d - lo
        # linear interpolation between x(t_k - lo dt) and x(t_k - (lo + 1) dt)
        return (1.0 - frac) * self._x(lo) + frac * self._x(lo + 1)

    def _x(self, back: int) -> float:
        idx = len(self._hist) - 1 - back
        return self._hist[idx] if idx >= 0 else self._x0

    # -- API -----------------------------------------------------------------------------------------
    def reset(self, x0: float = 0.0) -> None:
        """Forget the input history; the past is ``x0``. An ``x0`` that is not storable (``|x0| > X``,
        NaN, Inf) is replaced by 0 and flags a fault. The held output is ``clip(x0, y_min, y_max)``."""
        x0 = float(x0)
        ok = abs(x0) <= self._bound
        self._x0 = x0 if ok else 0.0
        self._hist: list[float] = []
        self._last_in = self._x0
        self._last_out = min(max(self._x0, self.y_min), self.y_max)
        self.fault = not ok
        self.fault_count = 0 if ok else 1

    def step(self, x: float) -> float:
        """Push one sample, return the shaped sample (always finite and inside [y_min, y_max])."""
        x = float(x)
        ok = abs(x) <= self._bound  # false for NaN and Inf too
        if not ok:
            x = self._last_in  # the last accepted input is stored instead
        self._hist.append(x)
        if len(self._hist) > 2 * CAPACITY:  # only the last CAPACITY samples can be reached
            del self._hist[:CAPACITY]
        self._last_in = x
        if ok:
            y = 0.0
            for a, d in zip(self._amps, self._delays):
                y += a * self._delayed(d)
            self._last_out = min(max(y, self.y_min), self.y_max)
            self.fault = False
        else:
            self.fault = True
            self.fault_count = min(self.fault_count + 1, _COUNT_MAX)
        return self._last_out

    @property
    def input_bound(self) -> float:
        """``X``, the largest storable ``|input|`` (a power of two, see the module docstring)."""
        return self._bound

    @property
    def config(self) -> dict:
        """The configuration in force (plain dict keyed by the Config field names; weights normalised)."""
        return {
            "amplitudes": np.array(self._amps),
            "times": np.array(self._delays) * self.dt,
            "count": len(self._amps),
            "dt": self.dt,
            "rounding": self.rounding,
            "y_min": self.y_min,
            "y_max": self.y_max,
        }

    def run(self, x) -> np.ndarray:
        """Shape a whole 1-D array; state carries over."""
        x = np.asarray(x, dtype=float)
        if x.ndim != 1:
            raise ValueError("x: expected a 1-D array")
        return np.array([self.step(xi) for xi in x])

    @property
    def delay_samples(self) -> int:
        """Longest delay in samples, as realised."""
        d = self._delays[-1]
        n = self._whole(d)
        if n is not None:
            return n
        return math.floor(d + 0.5) if self.rounding == "nearest" else math.floor(d) + 1

    @property
    def taps(self) -> tuple[np.ndarray, np.ndarray]:
        """(delays in samples, weights) of the realised FIR, from the impulse list."""
        acc: dict[int, float] = {}
        for a, d in zip(self._amps, self._delays):
            n = self._whole(d)
            if n is None and self.rounding == "nearest":
                n = math.floor(d + 0.5)
            if n is not None:
                acc[n] = acc.get(n, 0.0) + a
            else:
                lo = math.floor(d)
                acc[lo] = acc.get(lo, 0.0) + a * (1.0 - (d - lo))
                acc[lo + 1] = acc.get(lo + 1, 0.0) + a * (d - lo)
        keys = sorted(acc)
        return np.array(keys, dtype=np.int64), np.array([acc[k] for k in keys])
