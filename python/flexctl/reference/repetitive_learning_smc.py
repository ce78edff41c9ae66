"""Reference sliding-mode repetitive learning control with kernel transforms, plain numpy.

Written from the discretised laws of the sliding-mode repetitive learning paper on a three-axis R-theta-Z
direct-drive robot (ASME J. Dyn. Syst. Meas. Control 122, March 2000, sec. 2.4 and 3.1, eq. 36 and 40-46),
independently of the C++ core: agreement between the two is the test that matters.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .. import _validate as v
from .._contract import COUNT_MAX, Faults, reject


#: Compile-time capacities of the binding (shape functions, learning-grid points).
MAX_SHAPES = 512
MAX_GRID = 8192
MAX_AXES = 3

#: Config field names, in the order the checks are made (the first failure is reported).
FIELDS = ("dt", "period", "n_shapes", "alpha", "kernel_slope", "Lambda", "Gamma", "Q", "K", "K_L", "delta",
          "u_min", "u_max", "integral_limit")
_PER_AXIS = ("Lambda", "Gamma", "Q", "K", "K_L", "delta", "u_min", "u_max", "integral_limit")

_RULES = {  # the compiled core's rule texts, so that the two messages read alike
    "dt": "finite, > 0",
    "period": "finite, > 0, a whole number P of steps (|T/dt - P| <= 1e-9 T/dt; 8 eps for float), P <= 2^digits",
    "n_shapes": ">= 2, <= MaxShapes",
    "alpha": ">= 1, dividing P; L = P / alpha <= MaxGrid",
    "kernel_slope": "finite, > 0, span 2 / kernel_slope <= period",
    "Lambda": "finite, >= 0",
    "Gamma": "finite, >= 0",
    "Q": "finite, >= 0",
    "K": "finite, >= 0",
    "K_L": "finite, >= 0",
    "delta": "finite, > 0",
    "u_min": "finite, u_min < u_max on every axis",
    "u_max": "finite",
    "integral_limit": "finite, > 0 (the largest float: no anti-windup bound)",
}


def input_bound(Lambda, Gamma, Q, K, K_L, alpha: int, period: float) -> np.ndarray:
    """Per axis, the largest ``|e|``, ``|e_dot|`` accepted as an input (beyond it: a fault, as for NaN).

    ``X`` is the largest power of two with ``2 S X <= DBL_MAX``,
    ``S = (1 + Lambda + Gamma) (1 + Q + K + K_L alpha) + period + 1``: every term of one step
    (``s``, ``K s``, the learning increment, the integral) then stays below ``DBL_MAX / 2``, and the state
    (``z`` and ``C``) is clamped to ``+-X`` too, so no accepted step overflows and no moderate input can
    fault after a huge one. The compiled core uses the same bound (its ``storable_bound``).
    """
    a = 1.0 + np.abs(Lambda) + np.abs(Gamma)
    with np.errstate(over="ignore"):
        s = a * (1.0 + Q + K + K_L * alpha) + period + 1.0
    out = np.zeros(np.shape(s))
    for idx, sv in enumerate(np.atleast_1d(s)):
        if math.isfinite(sv):
            _, e = math.frexp(float(sv))  # S = m 2^e, 1/2 <= m < 1, so 2 S X <= 2^(e+1) X <= DBL_MAX
            out.flat[idx] = math.ldexp(1.0, 1023 - e)
    return out


_scalar = v.scalar


def _count(value, name: str) -> int:
    """An integer count (TypeError naming ``name`` for non-integers); its range is checked by the caller."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    return int(value)


class RepetitiveLearningSmc(Faults):
    r"""Sliding-mode repetitive learning control with trapezoidal kernel transforms, per axis.

    The method of "A Repetitive Learning Method Based on Sliding Mode for Robot Control" (ASME J. Dyn.
    Syst. Meas. Control 122(1), p. 40, 2000).
    Every axis is independent and runs the same law with its own gains.

    Sliding variable, **eq. 46** (the error sum kept with an anti-windup bound)::

        z_k = clip(z_(k-1) + e_k dt, -integral_limit, +integral_limit)
        s_k = e_dot_k + Lambda e_k + Gamma z_k

    Control, **eq. 36** (sgn(s) smoothed to s / (|s| + delta), sec. 2.4)::

        u_k = clip( w_hat_k - Q s_k / (|s_k| + delta) - K s_k,  u_min, u_max )

    Feedforward as an integral transform over one period, **eq. 43**, by the trapezoid rule on the
    learning grid ``tau_j = j h``, ``h = alpha dt``, ``j = 0..L-1``, ``L = P / alpha``, ``P = T / dt``. The
    grid is periodic, so every trapezoid weight is ``h``::

        w_hat(t) = h sum_j K(t, tau_j) I_hat(tau_j)

    Kernel, **eq. 40-42**: the periodic triangle of slope ``m`` (``kernel_slope``) and span ``s = 2/m``,
    ``K(t, tau) = max(0, 1 - m |tau - t|_T)`` with ``|.|_T`` the distance modulo ``T``, evaluated on
    integers: ``d = |i - j alpha| mod P``, ``d = min(d, P - d)``, ``K_j = max(0, 1 - m (d dt))``.

    Influence function on ``N`` periodic piecewise-linear hat functions with nodes ``n T / N``
    (**eq. 44**, Fig. 2): ``I_hat(tau) = (1 - f) C[n0] + f C[(n0 + 1) mod N]``, ``x = tau N / T``,
    ``n0 = floor(x)``, ``f = x - n0``; on the grid ``x = (j alpha N) / P`` formed in floating point from
    the integers.

    Learning, **eq. 45**, once every ``alpha`` steps (when ``i mod alpha == 0``), on the two hats active at
    the current point of the period, with ``K(t, t) = 1`` and this step's ``s`` (``u`` was computed with the
    old coefficients), ``x = (i N) / P``::

        C[n0]           -= K_L (1 - f) s alpha dt
        C[(n0 + 1) % N] -= K_L f s alpha dt

    Sign: with ``e = q - q_d`` the minus sign is the convergent one (the paper's eq. 45); flipped, the
    error grows. The one-period map from s to the coefficients' constant component has the gain
    ``K_L (T/N) / m`` against ``K``, so with the paper's gains the constant part of the error shrinks only
    by about ``K_L (T/N) / (m K)`` per period.

    Period bookkeeping uses integers only: the step counter ``k`` (from 0 after :meth:`reset`), the phase
    ``i = k mod P`` and ``t = i dt``. A faulted step still advances ``k``, so the phase stays locked to the
    periodic reference.

    Fault: an input that is not finite, or larger in magnitude than :func:`input_bound` on some axis, holds
    the last output of every axis, sets :attr:`fault`, increments :attr:`fault_count` (saturating at
    2^32 - 1) and leaves ``z``, ``C``, ``s`` and the feedforward as they were; the next good input clears
    the flag. Within the bound the state is kept storable: ``|z| <= min(integral_limit, X)`` and every
    updated coefficient is clamped to ``+-X`` (active only after inputs beyond ~1e290 with the paper's gains).

    Parameters
    ----------
    dt : float
        Feedback step, s (finite, > 0).
    period : float
        Period ``T`` of the reference, s; a whole number ``P`` of steps (to 1e-9 relative).
    n_shapes : int
        Number ``N`` of hat functions, 2..512.
    alpha : int
        Learning steps are every ``alpha`` feedback steps; must divide ``P``; ``P / alpha <= 8192``.
    kernel_slope : float
        Kernel slope ``m`` (> 0), span ``2/m <= T``.
    Lambda, Gamma, Q, K, K_L : float or array_like, shape (Axes,)
        Gains of eq. 46, 36 and 45 (finite, >= 0).
    delta : float or array_like, shape (Axes,)
        Boundary layer of the smoothed sgn (finite, > 0).
    u_min, u_max : float or array_like, shape (Axes,)
        Actuator limits, finite, ``u_min < u_max``.
    integral_limit : float or array_like, shape (Axes,), optional
        Anti-windup bound on the error integral ``z`` (finite, > 0; an infinity is ``NotFinite``). Default
        ``sys.float_info.max``: no bound.

    ``Axes`` is the longest of the per-axis parameters (1..3); scalars broadcast.

    Raises
    ------
    ValueError
        A parameter out of range or of a mismatched length; the message starts with its name and ``':'``
        (a :class:`flexctl._contract.ConfigError` with ``.field`` and ``.status`` for a rejected value).
    TypeError
        A parameter that is not made of real numbers (or a count that is not an integer).
    """

    def __init__(self, dt, period, n_shapes, alpha, kernel_slope, Lambda, Gamma, Q, K, K_L, delta, u_min, u_max,
                 integral_limit=np.finfo(float).max):
        dt = _scalar(dt, "dt")
        period = _scalar(period, "period")
        n_shapes = _count(n_shapes, "n_shapes")
        alpha = _count(alpha, "alpha")
        slope = _scalar(kernel_slope, "kernel_slope")
        raw = dict(Lambda=Lambda, Gamma=Gamma, Q=Q, K=K, K_L=K_L, delta=delta, u_min=u_min, u_max=u_max,
                   integral_limit=integral_limit)
        arrays = {}
        for name in _PER_AXIS:
            a = v.real_array(raw[name], name)
            if a.ndim > 1:
                raise ValueError(f"{name}: expected a scalar or a 1-D array, got shape {a.shape}")
            arrays[name] = a
        axes = max([1] + [a.shape[0] for a in arrays.values() if a.ndim == 1])
        if axes > MAX_AXES:
            name = next(n for n in _PER_AXIS if arrays[n].ndim == 1 and arrays[n].shape[0] > MAX_AXES)
            raise ValueError(f"{name}: expected a scalar or shape (Axes,) with 1 <= Axes <= {MAX_AXES}, "
                             f"got shape {arrays[name].shape}")
        for name in _PER_AXIS:
            a = arrays[name]
            if a.ndim == 0:
                arrays[name] = np.full(axes, float(a))
            elif a.shape[0] != axes:
                raise ValueError(f"{name}: expected a scalar or shape ({axes},) (Axes from the longest per-axis "
                                 f"parameter), got shape {a.shape}")

        # -- values, in the order of FIELDS --------------------------------------------------------------
        if not math.isfinite(dt):
            raise reject("dt", "NotFinite", _RULES["dt"])
        if not dt > 0.0:
            raise reject("dt", "OutOfRange", _RULES["dt"], f"got {dt!r}")
        if not math.isfinite(period):
            raise reject("period", "NotFinite", _RULES["period"])
        if not period > 0.0:
            raise reject("period", "OutOfRange", _RULES["period"], f"got {period!r}")
        ratio = period / dt
        if not (math.isfinite(ratio) and ratio <= 2.0**53):
            raise reject("period", "OutOfRange", _RULES["period"], f"period / dt = {ratio!r}")
        steps = round(ratio)
        if not (steps >= 1 and abs(ratio - steps) <= 1e-9 * ratio):
            raise reject("period", "OutOfRange", _RULES["period"], f"period / dt = {ratio!r}")
        if not 2 <= n_shapes:
            raise reject("n_shapes", "OutOfRange", _RULES["n_shapes"], f"got {n_shapes}")
        if n_shapes > MAX_SHAPES:
            raise reject("n_shapes", "TooLong", _RULES["n_shapes"], f"got {n_shapes}")
        if not alpha >= 1 or steps % alpha != 0:
            raise reject("alpha", "OutOfRange", _RULES["alpha"], f"alpha = {alpha}, P = {steps}")
        if steps // alpha > MAX_GRID:
            raise reject("alpha", "TooLong", _RULES["alpha"], f"P / alpha = {steps // alpha}")
        if not math.isfinite(slope):
            raise reject("kernel_slope", "NotFinite", _RULES["kernel_slope"])
        if not (slope > 0.0 and 2.0 / slope <= period):
            raise reject("kernel_slope", "OutOfRange", _RULES["kernel_slope"], f"got {slope!r}")
        for name in ("Lambda", "Gamma", "Q", "K", "K_L"):
            a = arrays[name]
            if not np.all(np.isfinite(a)):
                raise reject(name, "NotFinite", _RULES[name])
            if not np.all(a >= 0.0):
                raise reject(name, "OutOfRange", _RULES[name])
        if not np.all(np.isfinite(arrays["delta"])):
            raise reject("delta", "NotFinite", _RULES["delta"])
        if not np.all(arrays["delta"] > 0.0):
            raise reject("delta", "OutOfRange", _RULES["delta"])
        lo, hi = arrays["u_min"], arrays["u_max"]
        if not np.all(np.isfinite(lo)):
            raise reject("u_min", "NotFinite", _RULES["u_min"])
        if not np.all(np.isfinite(hi)):
            raise reject("u_max", "NotFinite", _RULES["u_max"])
        if not np.all(lo < hi):
            raise reject("u_min", "NotOrdered", _RULES["u_min"])
        lim = arrays["integral_limit"]
        if not np.all(np.isfinite(lim)):
            raise reject("integral_limit", "NotFinite", _RULES["integral_limit"])
        if not np.all(lim > 0.0):
            raise reject("integral_limit", "OutOfRange", _RULES["integral_limit"])

        self.dt = dt
        self.period = period
        self.n_shapes = n_shapes
        self.alpha = alpha
        self.kernel_slope = slope
        self._axes = axes
        self._P = int(steps)
        self._L = self._P // alpha
        for name in _PER_AXIS:
            setattr(self, "_" + name, arrays[name])
        self._bound = input_bound(self._Lambda, self._Gamma, self._Q, self._K, self._K_L, alpha, period)
        self._zlim = np.minimum(self._integral_limit, self._bound)
        # The grid's own constants: tau_j in steps, and the hats' node and weight at each tau_j (eq. 44)
        self._grid_steps = np.arange(self._L, dtype=np.int64) * alpha
        x = (self._grid_steps * n_shapes).astype(np.float64) / float(self._P)
        n0 = np.floor(x)
        self._grid_f = x - n0
        self._grid_n0 = n0.astype(np.int64)
        self._grid_n1 = (self._grid_n0 + 1) % n_shapes
        self._c = np.zeros((axes, n_shapes))
        self.reset()

    # -- state ---------------------------------------------------------------------------------------------
    def reset(self, keep_learning: bool = False) -> None:
        """Start a new run: ``k = 0``, ``z = 0``, ``s = 0``, ``u = clip(0, u_min, u_max)``, no fault,
        ``fault_count = 0``; the coefficients ``C`` are zeroed unless ``keep_learning``."""
        m = self._axes
        self._k = 0
        self._z = np.zeros(m)
        self._s = np.zeros(m)
        self._w = np.zeros(m)
        self._u = np.clip(np.zeros(m), self._u_min, self._u_max)
        self._fault = False
        self._fault_count = 0
        if not keep_learning:
            self._c = np.zeros((m, self.n_shapes))

    # -- the pieces of eq. 40-45, exposed for tests ------------------------------------------------------
    def kernel_weights(self, i: int) -> np.ndarray:
        """``K(t_i, tau_j)`` for every learning-grid point ``j`` (eq. 40-42 on integers), shape (L,)."""
        p = self._P
        d = np.abs(int(i) - self._grid_steps) % p
        d = np.minimum(d, p - d)
        return np.maximum(0.0, 1.0 - self.kernel_slope * (d * self.dt))

    def influence_on_grid(self, j=None) -> np.ndarray:
        """``I_hat(tau_j)`` of eq. 44 at the learning-grid points ``j`` (default: all), shape (Axes, len(j))."""
        if j is None:
            n0, n1, f = self._grid_n0, self._grid_n1, self._grid_f
        else:
            n0, n1, f = self._grid_n0[j], self._grid_n1[j], self._grid_f[j]
        return (1.0 - f) * self._c[:, n0] + f * self._c[:, n1]

    def _feedforward(self, i: int) -> np.ndarray:
        """eq. 43: the trapezoid sum, over the grid points where the kernel is non-zero (the rest add 0)."""
        kw = self.kernel_weights(i)
        support = np.flatnonzero(kw > 0.0)
        h = self.alpha * self.dt
        return h * (self.influence_on_grid(support) @ kw[support])

    # -- step ----------------------------------------------------------------------------------------------
    def _vector(self, value, name: str) -> np.ndarray:
        a = v.real_array(value, name)
        if a.ndim == 0 and self._axes == 1:
            a = a.reshape(1)
        if a.shape != (self._axes,):
            raise ValueError(f"{name}: expected shape ({self._axes},), got shape {a.shape}")
        return a

    def step(self, e, e_dot) -> np.ndarray:
        """One feedback step (eq. 46, 43, 36, then 45 on a learning step).

        Parameters
        ----------
        e, e_dot : float or array_like, shape (Axes,)
            Position error ``q - q_d`` and its rate (scalars allowed when Axes = 1).

        Returns
        -------
        ndarray, shape (Axes,)
            The clamped control (the held previous one on a fault).
        """
        e = self._vector(e, "e")
        e_dot = self._vector(e_dot, "e_dot")
        i = self._k % self._P
        self._k += 1  # a faulted step advances the phase too
        b = self._bound
        if not (np.all(np.abs(e) <= b) and np.all(np.abs(e_dot) <= b)):  # false for NaN
            self._fault = True
            self._fault_count = min(self._fault_count + 1, COUNT_MAX)
            return self._u.copy()
        dt = self.dt
        z = np.clip(self._z + e * dt, -self._zlim, self._zlim)  # eq. 46, the sum (anti-windup, storable)
        s = e_dot + self._Lambda * e + self._Gamma * z  # eq. 46
        w = self._feedforward(i)  # eq. 43 with the old coefficients
        u = w - self._Q * s / (np.abs(s) + self._delta) - self._K * s  # eq. 36
        u = np.clip(u, self._u_min, self._u_max)
        if i % self.alpha == 0:  # eq. 45, K(t, t) = 1
            n = self.n_shapes
            x = float(i * n) / float(self._P)
            n0 = math.floor(x)
            f = x - n0
            g = self._K_L * s * (self.alpha * dt)
            b = self._bound  # keep the coefficients storable (active only after inputs beyond ~1e290)
            self._c[:, n0 % n] = np.clip(self._c[:, n0 % n] - (1.0 - f) * g, -b, b)
            self._c[:, (n0 + 1) % n] = np.clip(self._c[:, (n0 + 1) % n] - f * g, -b, b)
        self._z, self._s, self._w, self._u = z, s, w, u
        self._fault = False
        return u.copy()

    def run(self, E, EDOT) -> np.ndarray:
        """:meth:`step` over the rows of ``E``, ``EDOT`` (shape (T, Axes), or (T,) when Axes = 1) -> (T, Axes)."""
        e = v.real_array(E, "E")
        ed = v.real_array(EDOT, "EDOT")
        m = self._axes
        if e.ndim == 1 and m == 1:
            e = e.reshape(-1, 1)
        if ed.ndim == 1 and m == 1:
            ed = ed.reshape(-1, 1)
        if e.ndim != 2 or e.shape[1] != m:
            raise ValueError(f"E: expected shape (T, {m}), got shape {e.shape}")
        if ed.shape != e.shape:
            raise ValueError(f"EDOT: expected shape {e.shape}, got shape {ed.shape}")
        out = np.empty_like(e)
        for r in range(e.shape[0]):
            out[r] = self.step(e[r], ed[r])
        return out

    def seek(self, k) -> None:
        """Set the step counter to ``k`` (>= 0; the phase becomes ``k mod P``), nothing else: e.g. to resume at
        the right point of the period after steps that were not fed to the controller."""
        k = _count(k, "k")
        if k < 0:
            raise ValueError(f"k: must be >= 0, got {k}")
        self._k = k

    # -- read-outs -----------------------------------------------------------------------------------------
    @property
    def input_bound(self) -> np.ndarray:
        """Per axis, the largest accepted ``|e|``, ``|e_dot|`` (see :func:`input_bound`), shape (Axes,)."""
        return self._bound.copy()

    @property
    def axes(self) -> int:
        return self._axes

    @property
    def steps_per_period(self) -> int:
        """``P = T / dt``."""
        return self._P

    @property
    def grid_size(self) -> int:
        """``L = P / alpha``, the learning-grid points per period."""
        return self._L

    @property
    def coefficients(self) -> np.ndarray:
        """The hat coefficients ``C`` (a copy), shape (Axes, N)."""
        return self._c.copy()

    @property
    def feedforward(self) -> np.ndarray:
        """The last ``w_hat`` (eq. 43), shape (Axes,)."""
        return self._w.copy()

    @property
    def s(self) -> np.ndarray:
        """The last sliding variable (eq. 46), shape (Axes,)."""
        return self._s.copy()

    @property
    def integral(self) -> np.ndarray:
        """The error integral ``z``, shape (Axes,)."""
        return self._z.copy()

    @property
    def u(self) -> np.ndarray:
        """The held output, shape (Axes,)."""
        return self._u.copy()

    @property
    def k(self) -> int:
        """Steps since :meth:`reset` (faulted ones included)."""
        return self._k

    @property
    def phase(self) -> int:
        """``k mod P``: the index in the period of the next step."""
        return self._k % self._P

