"""Reference SMCPE (sliding mode control with perturbation estimation), plain numpy.

Written from Jalili & Olgac (1998), "Time-optimal/sliding mode control implementation for robust tracking of
uncertain flexible structures", Mechatronics 8, sec. 3 (the method of Elmali & Olgac, 1992), independently of
the C++ core: agreement between the two is the test that matters.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from .. import _validate as v
from .._contract import COUNT_MAX, Faults, largest_power_of_two_at_most, reject

_EPS = float(np.finfo(np.float64).eps)
_DBL_MAX = float(np.finfo(np.float64).max)

#: Config field names, in the order the checks are made (the first failure is reported).
FIELDS = ("dt", "surface", "P", "k", "eps", "B", "u_min", "u_max")

_RULES = {
    "dt": "finite, > 0, and 1/dt finite",
    "surface": "finite; each row's lambda^(N-1) + C_(N-2) lambda^(N-2) + ... + C_0 strictly Hurwitz",
    "P": "finite, >= 0",
    "k": "finite, >= 0",
    "eps": "finite, > 0, and 1/eps finite",
    "B": "finite, |det(B/scale)| > 16 eps_machine with scale = max|B_ij|, and B^-1 finite",
    "u_min": "finite, u_min < u_max on every axis",
    "u_max": "finite",
}


_scalar = v.scalar


def _per_axis(value, name: str, m: int) -> np.ndarray:
    """Scalar (broadcast to every axis) or shape (m,); may be non-finite (checked by the caller)."""
    a = v.real_array(value, name)
    if a.ndim == 0:
        a = np.full(m, float(a))
    if a.shape != (m,):
        raise ValueError(f"{name}: expected a scalar or shape ({m},), got shape {a.shape}")
    return a


def _input_matrix_shape(B, m: int | None = None) -> np.ndarray:
    b = v.real_array(B, "B")
    if b.ndim == 0:
        b = b.reshape(1, 1)
    if b.ndim != 2 or b.shape[0] != b.shape[1] or b.shape[0] < 1:
        raise ValueError(f"B: expected a scalar or a square (M, M) array, got shape {b.shape}")
    if m is not None and b.shape[0] != m:
        raise ValueError(f"B: expected shape ({m}, {m}), got shape {b.shape}")
    return b


def _check_nonnegative(a: np.ndarray, name: str) -> None:
    if not np.all(np.isfinite(a)):
        raise reject(name, "NotFinite", _RULES[name])
    if np.any(a < 0):
        raise reject(name, "OutOfRange", _RULES[name])


def _invert(b: np.ndarray) -> np.ndarray:
    """``B^-1`` after the singularity test, on ``B/scale`` (scale = max|B_ij|); raises naming ``B``."""
    if not np.all(np.isfinite(b)):
        raise reject("B", "NotFinite", _RULES["B"])
    scale = float(np.max(np.abs(b)))
    if not scale > 0.0:
        raise reject("B", "Singular", _RULES["B"], "B = 0")
    bn = b / scale  # entries in [-1, 1]: the determinant cannot overflow or underflow spuriously
    det = float(np.linalg.det(bn))
    # Relative singularity test: |det| against 1, the size det could have for entries of this magnitude.
    if not abs(det) > 16.0 * _EPS:
        raise reject("B", "Singular", _RULES["B"], f"|det(B/scale)| = {abs(det):.3g}")
    try:
        with np.errstate(all="ignore"):
            inv = np.linalg.inv(bn) / scale
    except np.linalg.LinAlgError:
        raise reject("B", "Singular", _RULES["B"]) from None
    if not np.all(np.isfinite(inv)):
        raise reject("B", "NotFinite", _RULES["B"], "B^-1 overflows")
    return inv


def _storable_bound(dt: float, b_inv: np.ndarray) -> float:
    """``Lx``: the largest power of two <= DBL_MAX / (8 (1/dt) max(1, ||B^-1||_inf)).

    With ``|x^(N-1)| <= Lx`` for the new and the stored sample, the backward difference is at most
    ``2 Lx / dt <= DBL_MAX / (4 max(1, ||B^-1||_inf))``: it cannot overflow, and neither can ``B^-1`` times
    it, whatever is stored, so a stored sample never makes a later moderate input fault.
    """
    with np.errstate(all="ignore"):
        norm = float(np.max(np.sum(np.abs(b_inv), axis=1)))
        q = _DBL_MAX / (8.0 * (1.0 / dt) * max(1.0, norm))
    return largest_power_of_two_at_most(q)


def _strictly_hurwitz(coeffs) -> bool:
    """Exact Hurwitz test of lambda^d + coeffs[d-1] lambda^(d-1) + ... + coeffs[0].

    The float coefficients are taken as exact rationals and the leading principal minors of the Hurwitz
    matrix H[i][j] = a_(2j - i) (1-based; a_0 = 1 the leading coefficient, a_i = coeffs[d - i]) are
    obtained as running products of the pivots of a fraction-exact Gaussian elimination without pivoting.
    All minors > 0 <=> all roots in the open left half-plane (Hurwitz criterion). Exact arithmetic makes
    the marginal cases (a root on the imaginary axis) come out as rejected, never as rounding noise.
    """
    d = len(coeffs)
    if d == 0:
        return True  # N = 1: s = e, nothing to check
    a = [Fraction(1)] + [Fraction(float(coeffs[d - i])) for i in range(1, d + 1)]

    def coef(k: int) -> Fraction:
        return a[k] if 0 <= k <= d else Fraction(0)

    h = [[coef(2 * (j + 1) - (i + 1)) for j in range(d)] for i in range(d)]
    for p in range(d):
        pivot = h[p][p]
        # Delta_(p+1) = Delta_p * pivot, with Delta_p > 0 already: the sign of the pivot decides.
        if pivot <= 0:
            return False
        for r in range(p + 1, d):
            f = h[r][p] / pivot
            if f:
                for c in range(p, d):
                    h[r][c] -= f * h[p][c]
    return True


class Smcpe(Faults):
    r"""Sliding mode control with perturbation estimation, for ``M`` coordinates of order ``N``.

    Method of Jalili & Olgac (1998), sec. 3 (after Elmali & Olgac, 1992). Plant (their eq. 8-9):
    ``x_j^(N) = f_j(X) + (B u)_j + Psi_j`` with the perturbation lumping every unknown part,
    ``Psi = dF + dB u + d = x^(N) - B u - f`` (**eq. 9**).

    Sliding variable (eq. 10), a Hurwitz polynomial of the tracking error ``e_j = x_j - x_jd``::

        s_j = sum_{k=0}^{N-2} C_{j,k} e_j^(k) + e_j^(N-1)          (C_{j,N-1} = 1)

    Target s-dynamics (eq. 11, sgn smoothed to sat, eq. 14): ``s_j' = -P_j s_j - k_j sat(s_j / eps_j)``,
    ``sat(z) = clip(z, -1, 1)``. The control that enforces it (**eq. 12**) is::

        u = B^-1 [ w - f - Psi_hat ],   w = -P s - k sat(s / eps) + x_d^(N) - xi,
        xi_j = sum_{k=0}^{N-2} C_{j,k} e_j^(k+1)                                          (eq. 13)

    The perturbation estimate is eq. 9 one sample late, with the backward difference of **eq. 15** for the
    unmeasured ``x^(N)``: ``Psi_hat(t) = xhat - B u(t - dt) - f``, ``xhat = [x^(N-1)(t) - x^(N-1)(t - dt)] / dt``.
    Substituted into eq. 12, ``f`` cancels and ``B^-1 B u(t - dt) = u(t - dt)``, which gives the
    **increment form** this class computes::

        u(t) = clip( u(t - dt) + B^-1 [w - xhat],  u_min, u_max )

    Only the nominal ``B`` is needed. ``u(t - dt)`` is the value actually applied (after the actuator clamp).

    State and step (the rules the compiled core follows too)
    --------------------------------------------------------
    * State: the held output ``u`` (after :meth:`reset`: ``clip(0, u_min, u_max)``, the rest value), the
      estimator pair ``(xhat_e, u_e)`` with ``Psi_hat = xhat_e - B u_e`` (both 0 after reset), the last
      sample ``x_last`` of ``x^(N-1)`` and a *primed* flag (false after reset and after every fault).
    * Primed step: ``d = w - xhat`` and ``u_new = clip(u + B^-1 d)``. Not primed (no valid previous
      sample): ``d = w - xhat_e`` and ``u_new = clip(u_e + B^-1 d)``, i.e. ``clip(B^-1 (w - Psi_hat))`` with
      the last committed estimate (0 after reset: the full law of eq. 12 with ``Psi_hat = 0``).
    * **Fault** iff an entry of ``d`` or of ``B^-1 d`` is not finite, or some ``|x_j^(N-1)| > Lx`` (false
      for NaN: a fault). ``Lx`` (:attr:`storable_bound`) is the largest power of two
      ``<= DBL_MAX / (8 (1/dt) max(1, ||B^-1||_inf))``: a stored sample within it can never make the next
      backward difference overflow. On a fault the held ``u`` is returned, :attr:`fault` is set,
      :attr:`fault_count` incremented (saturating at 2^32 - 1), the step is *not primed* afterwards, and
      nothing else changes. Non-finite ``x`` or ``xd`` always end up in ``d``, so they fault too.
    * Commit (no fault): if primed, ``xhat_e = xhat`` and ``u_e`` = the previous output; then ``u = u_new``,
      ``s``, ``x_last = x^(N-1)``, primed, no fault. ``u_new`` is always finite (clipping +-inf gives a limit).
    * Estimator loop: the estimate feeds the last applied input back, ``u_k = (I - B_true B^-1) u_(k-1) + ...``,
      so the loop is stable only if every eigenvalue of ``B_true B^-1`` lies in (0, 2): the nominal ``B`` may
      be off by less than a factor of two in the input gain seen within one sample.

    Parameters
    ----------
    dt : float
        Sample period (the paper's tau), s; finite, > 0, with ``1/dt`` finite.
    surface : array_like, shape (M, N-1) or (N-1,)
        ``C_{j,0..N-2}``; a 1-D array is used for every axis. ``N = surface.shape[-1] + 1`` (empty: ``N = 1``,
        ``s = e``). Each row's ``lambda^(N-1) + C_{N-2} lambda^(N-2) + ... + C_0`` must be strictly Hurwitz.
    P, k, eps : float or array_like, shape (M,)
        Linear reaching gain (>= 0), switching gain (>= 0) and boundary-layer width (> 0, ``1/eps`` finite).
    B : float or array_like, shape (M, M)
        Nominal input matrix; fixes ``M``. With ``scale = max|B_ij|``: rejected as singular when
        ``|det(B/scale)| <= 16 eps_machine``, and when ``B^-1 = inv(B/scale)/scale`` is not finite.
        ``B^-1`` is computed once here (and in :meth:`set_input_matrix`).
    u_min, u_max : float or array_like, shape (M,)
        Actuator limits, finite, ``u_min < u_max`` on every axis.

    The checks are made in the order dt, surface, P, k, eps, B, u_min, u_max (after the types and shapes);
    the first failure is reported.

    Raises
    ------
    ValueError
        A parameter out of range or of the wrong shape; the message starts with its name and ``':'``
        (a :class:`flexctl._contract.ConfigError` with ``.field`` and ``.status`` for a rejected value).
    TypeError
        A parameter that is not made of real numbers.
    """

    def __init__(self, dt, surface, P, k, eps, B, u_min, u_max):
        # Types and shapes first (B fixes M), then the values in the contract's order.
        dt = _scalar(dt, "dt")
        b = _input_matrix_shape(B)
        m = b.shape[0]
        c = v.real_array(surface, "surface")
        if c.ndim == 1:
            c = np.tile(c, (m, 1))
        elif c.ndim != 2 or c.shape[0] != m:
            raise ValueError(f"surface: expected shape ({m}, N-1) or (N-1,), got shape {c.shape}")
        p = _per_axis(P, "P", m)
        kk = _per_axis(k, "k", m)
        ee = _per_axis(eps, "eps", m)
        lo = _per_axis(u_min, "u_min", m)
        hi = _per_axis(u_max, "u_max", m)

        if not math.isfinite(dt):
            raise reject("dt", "NotFinite", _RULES["dt"])
        if not dt > 0.0:
            raise reject("dt", "OutOfRange", _RULES["dt"], f"got {dt!r}")
        if not math.isfinite(1.0 / dt):
            raise reject("dt", "NotFinite", _RULES["dt"], f"1/dt overflows for dt = {dt!r}")
        if not np.all(np.isfinite(c)):
            raise reject("surface", "NotFinite", _RULES["surface"])
        for j in range(m):
            if not _strictly_hurwitz(c[j]):
                raise reject("surface", "NotHurwitz", _RULES["surface"], f"row {j} (C = {c[j].tolist()})")
        _check_nonnegative(p, "P")
        _check_nonnegative(kk, "k")
        if not np.all(np.isfinite(ee)):
            raise reject("eps", "NotFinite", _RULES["eps"])
        if not np.all(ee > 0):
            raise reject("eps", "OutOfRange", _RULES["eps"])
        with np.errstate(divide="ignore", over="ignore"):
            if not np.all(np.isfinite(1.0 / ee)):
                raise reject("eps", "NotFinite", _RULES["eps"], "1/eps overflows")
        b_inv = _invert(b)
        if not np.all(np.isfinite(lo)):
            raise reject("u_min", "NotFinite", _RULES["u_min"])
        if not np.all(np.isfinite(hi)):
            raise reject("u_max", "NotFinite", _RULES["u_max"])
        if not np.all(lo < hi):
            raise reject("u_min", "NotOrdered", _RULES["u_min"])

        self.dt = dt
        self._m, self._n = m, c.shape[1] + 1
        self._c, self._p, self._k, self._eps = c, p, kk, ee
        self._b, self._b_inv = b.copy(), b_inv
        self._u_min, self._u_max = lo, hi
        self._lx = _storable_bound(dt, b_inv)
        self.reset()

    # -- input matrix --------------------------------------------------------------------------------
    def set_input_matrix(self, B) -> None:
        """Replace the nominal ``B`` (and ``B^-1``, ``Lx``) for a state-dependent ``B(X)``; the state is kept.

        Validated like the constructor's ``B``; on error nothing changes.
        """
        b = _input_matrix_shape(B, self._m)
        b_inv = _invert(b)
        self._b, self._b_inv = b.copy(), b_inv
        self._lx = _storable_bound(self.dt, b_inv)

    # -- state ---------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the past: ``u = clip(0, u_min, u_max)`` (the rest value), ``s = 0``, estimator pair 0,
        no previous sample, no fault, ``fault_count = 0``."""
        m = self._m
        self._u = np.clip(np.zeros(m), self._u_min, self._u_max)
        self._s = np.zeros(m)
        self._xhat_e = np.zeros(m)
        self._u_e = np.zeros(m)
        self._psi = np.zeros(m)
        self._x_last = np.zeros(m)  # unused until primed
        self._primed = False
        self._fault = False
        self._fault_count = 0

    def _shaped(self, value, name: str, cols: int) -> np.ndarray:
        a = v.real_array(value, name)
        m = self._m
        if m == 1 and a.ndim == 1 and a.shape[0] == cols:
            a = a.reshape(1, cols)
        if a.shape != (m, cols):
            alt = f" or ({cols},)" if m == 1 else ""
            raise ValueError(f"{name}: expected shape ({m}, {cols}){alt}, got shape {a.shape}")
        return a

    def _hold(self) -> np.ndarray:
        self._fault = True
        self._fault_count = min(self._fault_count + 1, COUNT_MAX)
        self._primed = False
        return self._u.copy()

    def step(self, x, xd) -> np.ndarray:
        """One sample of the increment form of eq. 12 with the estimate of eq. 9/15.

        Parameters
        ----------
        x : array_like, shape (M, N) (or (N,) when M = 1)
            Measured derivatives 0..N-1 of each coordinate (column i is the i-th derivative).
        xd : array_like, shape (M, N+1) (or (N+1,) when M = 1)
            Desired derivatives 0..N.

        Returns
        -------
        ndarray, shape (M,)
            The clamped input to apply (the held previous one on a fault).
        """
        n = self._n
        x = self._shaped(x, "x", n)
        xd = self._shaped(xd, "xd", n + 1)
        top = x[:, n - 1]
        if not np.all(np.abs(top) <= self._lx):  # also false for NaN
            return self._hold()
        with np.errstate(all="ignore"):  # overflow and NaN are caught below as a non-finite d or B^-1 d
            e = x - xd[:, :n]
            c = self._c
            s = e[:, n - 1] + np.sum(c * e[:, : n - 1], axis=1)  # eq. 10 with C_{j,N-1} = 1
            xi = np.sum(c * e[:, 1:], axis=1)  # eq. 13
            sat = np.clip(s / self._eps, -1.0, 1.0)  # eq. 14
            w = -self._p * s - self._k * sat + xd[:, n] - xi  # eq. 12 without f and Psi_hat
            if self._primed:
                xhat = (top - self._x_last) / self.dt  # eq. 15 for x^(N)
                d = w - xhat
                base = self._u
            else:
                xhat = None
                d = w - self._xhat_e
                base = self._u_e
            bd = self._b_inv @ d
            if not (np.all(np.isfinite(d)) and np.all(np.isfinite(bd))):
                return self._hold()
            u_new = np.clip(base + bd, self._u_min, self._u_max)
        if xhat is not None:
            self._xhat_e = xhat
            self._u_e = self._u
            with np.errstate(all="ignore"):
                self._psi = xhat - self._b @ self._u  # formed with the B in force now (kept by set_input_matrix)
        self._u = u_new
        self._s = s
        self._x_last = top.copy()
        self._primed = True
        self._fault = False
        return u_new.copy()

    def run(self, X, XD) -> np.ndarray:
        """Repeated :meth:`step` over a record; the state carries over.

        ``X`` has shape (T, M, N) (or (T, N) when M = 1), ``XD`` (T, M, N+1) (or (T, N+1)); returns (T, M).
        """
        xs = v.real_array(X, "X")
        xds = v.real_array(XD, "XD")
        m, n = self._m, self._n
        if m == 1 and xs.ndim == 2:
            xs = xs.reshape(xs.shape[0], 1, xs.shape[1])
        if m == 1 and xds.ndim == 2:
            xds = xds.reshape(xds.shape[0], 1, xds.shape[1])
        if xs.ndim != 3 or xs.shape[1:] != (m, n):
            raise ValueError(f"X: expected shape (T, {m}, {n}), got shape {np.shape(X)}")
        if xds.ndim != 3 or xds.shape[1:] != (m, n + 1):
            raise ValueError(f"XD: expected shape (T, {m}, {n + 1}), got shape {np.shape(XD)}")
        if xds.shape[0] != xs.shape[0]:
            raise ValueError(f"XD: expected {xs.shape[0]} samples like X, got {xds.shape[0]}")
        out = np.empty((xs.shape[0], m))
        for i in range(xs.shape[0]):
            out[i] = self.step(xs[i], xds[i])
        return out

    # -- read-only views -----------------------------------------------------------------------------
    @property
    def config(self) -> dict:
        """The configuration in force, a plain dict of copies keyed by the Config field names
        (per-axis values expanded to shape (M,), ``surface`` to (M, N-1), ``B`` to (M, M))."""
        return {
            "dt": self.dt,
            "surface": self._c.copy(),
            "P": self._p.copy(),
            "k": self._k.copy(),
            "eps": self._eps.copy(),
            "B": self._b.copy(),
            "u_min": self._u_min.copy(),
            "u_max": self._u_max.copy(),
        }

    @property
    def M(self) -> int:
        """Number of coordinates (inputs)."""
        return self._m

    @property
    def N(self) -> int:
        """Order of each coordinate (``x^(N)`` is driven by ``u``)."""
        return self._n

    @property
    def storable_bound(self) -> float:
        """``Lx``: an input with some ``|x_j^(N-1)| > Lx`` is a fault (see the class docstring)."""
        return self._lx

    @property
    def s(self) -> np.ndarray:
        """Sliding variable of the last committed step (0 after reset)."""
        return self._s.copy()

    @property
    def perturbation(self) -> np.ndarray:
        """Perturbation estimate ``Psi_hat = xhat_e - B u_e`` (eq. 9 with f = 0; 0 after reset), formed when the
        estimator pair was committed, with the ``B`` in force then (:meth:`set_input_matrix` does not change it)."""
        return self._psi.copy()

    @property
    def u(self) -> np.ndarray:
        """Last output (the applied, clamped input; held through faults; the rest value after reset)."""
        return self._u.copy()

