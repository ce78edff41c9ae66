"""Reference impulse-train shaper, straight from seed 000 eq. 7: y(t_k) = sum_i A_i x(t_k - t_i).

The delayed input x(t_k - t_i) is read from the full input history: with ``rounding="split"`` by linear
interpolation between the two samples around ``t_k - t_i``, with ``"nearest"`` from the nearest sample
(``floor(d + 1/2)``, ties to the longer delay). Before the first sample the history holds ``x0``. Delays within
4 machine epsilons (relative: two ulps) of a whole sample count as whole. The longest realised delay must be at
most ``CAPACITY - 1`` samples. A non-finite input is replaced by the previous
input in the history and the previous output is returned (``fault`` set).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as v

_SNAP = 4.0 * np.finfo(np.float64).eps
CAPACITY = 1 << 16  # same bound as flexctl._core.ImpulseShaper, for API parity


class ImpulseShaper:
    """Same API as :class:`flexctl._core.ImpulseShaper`.

    ``ImpulseShaper(shaper, dt, rounding="split")`` or ``ImpulseShaper(amplitudes, times, dt, rounding="split")``.
    """

    def __init__(self, *args, rounding: str = "split", y_min: float = -math.inf, y_max: float = math.inf, **kw):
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
        a = v.vector(amplitudes, "amplitudes")
        t = v.vector(times, "times")
        if a.size < 1:
            raise ValueError("amplitudes: at least one impulse is required")
        if t.size != a.size:
            raise ValueError("times: must have the same length as amplitudes")
        if np.any(t < 0) or np.any(np.diff(t) < 0):
            raise ValueError("times: must be >= 0 and ascending")
        total = float(a.sum())
        if total == 0.0 or not math.isfinite(total):
            raise ValueError("amplitudes: must sum to a finite non-zero value")
        self.dt = v.positive(dt, "dt")
        if rounding not in ("split", "nearest", "round"):
            raise ValueError(f"rounding: must be 'split' or 'nearest', got {rounding!r}")
        self.rounding = "nearest" if rounding == "round" else rounding
        if not y_min < y_max:
            raise ValueError("y_min/y_max: must satisfy y_min < y_max")
        self.y_min, self.y_max = float(y_min), float(y_max)
        self._amps = [float(x) / total for x in a]
        self._delays = [float(x) / self.dt for x in t]
        if not math.isfinite(self._delays[-1]) or self._delays[-1] > CAPACITY:
            raise ValueError(f"times: the longest delay needs more than {CAPACITY - 1} samples of history")
        self.reset()
        if self.delay_samples > CAPACITY - 1:
            raise ValueError(f"times: the longest delay needs more than {CAPACITY - 1} samples of history")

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
        """Forget the input history; the past is x0."""
        ok = math.isfinite(x0)
        self._x0 = float(x0) if ok else 0.0
        self._hist: list[float] = []
        self._last_in = self._x0
        self._last_out = min(max(self._x0, self.y_min), self.y_max)
        self.fault = not ok
        self.fault_count = 0 if ok else 1

    def step(self, x: float) -> float:
        """Push one sample, return the shaped sample."""
        x = float(x)
        ok = math.isfinite(x)
        if not ok:
            x = self._last_in
        self._hist.append(x)
        if len(self._hist) > 2 * CAPACITY:  # only the last CAPACITY samples can be reached
            del self._hist[:CAPACITY]
        self._last_in = x
        y = 0.0
        for a, d in zip(self._amps, self._delays):
            y += a * self._delayed(d)
        ok = ok and math.isfinite(y)
        if ok:
            self._last_out = min(max(y, self.y_min), self.y_max)
        self.fault = not ok
        self.fault_count += 0 if ok else 1
        return self._last_out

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
