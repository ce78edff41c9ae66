"""Reference SMCPE (sliding mode control with perturbation estimation), plain numpy.

Written from ALGORITHMS.md section 1 and seed 000 sec. 3 (Jalili & Olgac 1998, after Elmali & Olgac 1992),
independently of the C++ core: agreement between the two is the test that matters.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from .. import _validate as v

_EPS = float(np.finfo(np.float64).eps)


def _per_axis(value, name: str, m: int) -> np.ndarray:
    """Scalar (broadcast to every axis) or shape (m,)."""
    a = v.real_array(value, name)
    if a.ndim == 0:
        a = np.full(m, float(a))
    if a.shape != (m,):
        raise ValueError(f"{name}: expected a scalar or shape ({m},), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite")
    return a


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


class Smcpe:
    r"""Sliding mode control with perturbation estimation, for ``M`` coordinates of order ``N``.

    Plant (seed 000 eq. 8-9): ``x_j^(N) = f_j(X) + (B u)_j + Psi_j`` with the perturbation lumping every unknown
    part, ``Psi = dF + dB u + d = x^(N) - B u - f`` (**eq. 9**).

    Sliding variable (eq. 10), a Hurwitz polynomial of the tracking error ``e_j = x_j - x_jd``::

        s_j = sum_{k=0}^{N-2} C_{j,k} e_j^(k) + e_j^(N-1)          (C_{j,N-1} = 1)

    Target s-dynamics (eq. 11, sgn smoothed to sat, eq. 14): ``s_j' = -P_j s_j - k_j sat(s_j / eps_j)``,
    ``sat(z) = clip(z, -1, 1)``. The control that enforces it (**eq. 12**) is::

        u = B^-1 [ -P s - k sat(s / eps) - f - Psi_hat + x_d^(N) - xi ],   xi_j = sum_{k=0}^{N-2} C_{j,k} e_j^(k+1)

    (eq. 13 for xi). The perturbation estimate uses eq. 9 one sample late, with the backward difference of
    **eq. 15** for the unmeasured ``x^(N)``::

        Psi_hat(t) = [x^(N-1)(t) - x^(N-1)(t - dt)] / dt - B u(t - dt) - f(X(t))

    Substituted into eq. 12, ``f`` cancels, so this class takes ``f = 0`` throughout and needs only the
    nominal ``B``. ``u(t - dt)`` is the value actually applied, after the actuator clamp
    ``u = clip(B^-1 v, u_min, u_max)``.

    Conventions
    -----------
    * First step after construction or :meth:`reset`: there is no previous sample, so ``Psi_hat = 0``
      (the full law of eq. 12 with ``f = 0``).
    * A step is a fault when an input (``x`` or ``xd``) is not finite, or when the law overflows: the
      bracket of the increment form ``u = u(t - dt) + B^-1 [-P s - k sat(s/eps) + x_d^(N) - xi - xhat^(N)]``
      (on a step without a previous sample: the same bracket with ``Psi_hat`` for ``xhat^(N)``), or the clamped
      ``u``, is not finite. Finite inputs so huge that this overflows (near the largest float) are faults too.
      On a fault the previous output is returned and held, ``fault`` is set, ``fault_count`` incremented, and
      nothing else is committed. The step after a fault has no valid previous sample either: it reuses the
      last committed ``Psi_hat`` (0 if none) instead of a backward difference; the difference resumes on the
      step after that.
    * Estimator loop: the estimate feeds the last applied input back, ``u_k = (I - B_true B^-1) u_(k-1) + ...``,
      so the loop is stable only if every eigenvalue of ``B_true B^-1`` lies in (0, 2): the nominal ``B`` may be
      off by less than a factor of two in the input gain seen within one sample (ALGORITHMS.md section 1).

    Parameters
    ----------
    dt : float
        Sample period (the seeds' tau), s; finite and > 0.
    surface : array_like, shape (M, N-1) or (N-1,)
        ``C_{j,0..N-2}``; a 1-D array is used for every axis. ``N = surface.shape[-1] + 1`` (empty: ``N = 1``,
        ``s = e``). Each row's ``lambda^(N-1) + C_{N-2} lambda^(N-2) + ... + C_0`` must be strictly Hurwitz.
    P, k, eps : float or array_like, shape (M,)
        Linear reaching gain (>= 0), switching gain (>= 0) and boundary-layer width (> 0).
    B : float or array_like, shape (M, M)
        Nominal input matrix; fixes ``M``. Rejected when ``|det B| <= 16 eps_machine max|B_ij|^M``.
        ``B^-1`` is computed once here (and in :meth:`set_input_matrix`).
    u_min, u_max : float or array_like, shape (M,)
        Actuator limits, finite, ``u_min < u_max`` on every axis.

    Raises
    ------
    ValueError
        A parameter out of range or of the wrong shape (the message starts with its name).
    TypeError
        A parameter that is not made of real numbers.
    """

    def __init__(self, dt, surface, P, k, eps, B, u_min, u_max):
        self.dt = v.positive(dt, "dt")
        b = self._input_matrix_shape(B)
        m = b.shape[0]
        self._m = m
        c = v.real_array(surface, "surface")
        if c.ndim == 1:
            c = np.tile(c, (m, 1))
        elif c.ndim != 2 or c.shape[0] != m:
            raise ValueError(f"surface: expected shape ({m}, N-1) or (N-1,), got shape {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("surface: must be finite")
        for j in range(m):
            if not _strictly_hurwitz(c[j]):
                raise ValueError(f"surface: row {j} is not a strictly Hurwitz polynomial (C = {c[j].tolist()})")
        self._c = c
        self._n = c.shape[1] + 1
        self._p = _per_axis(P, "P", m)
        if np.any(self._p < 0):
            raise ValueError("P: must be >= 0")
        self._k = _per_axis(k, "k", m)
        if np.any(self._k < 0):
            raise ValueError("k: must be >= 0")
        self._eps = _per_axis(eps, "eps", m)
        if np.any(self._eps <= 0):
            raise ValueError("eps: must be > 0")
        self._b, self._b_inv = self._invert(b)
        self._u_min = _per_axis(u_min, "u_min", m)
        self._u_max = _per_axis(u_max, "u_max", m)
        if not np.all(self._u_min < self._u_max):
            raise ValueError("u_min: must be < u_max on every axis")
        self.reset()

    # -- input matrix --------------------------------------------------------------------------------
    def _input_matrix_shape(self, B, m: int | None = None) -> np.ndarray:
        b = v.real_array(B, "B")
        if b.ndim == 0:
            b = b.reshape(1, 1)
        if b.ndim != 2 or b.shape[0] != b.shape[1] or b.shape[0] < 1:
            raise ValueError(f"B: expected a scalar or a square (M, M) array, got shape {b.shape}")
        if m is not None and b.shape[0] != m:
            raise ValueError(f"B: expected shape ({m}, {m}), got shape {b.shape}")
        return b

    @staticmethod
    def _invert(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not np.all(np.isfinite(b)):
            raise ValueError("B: must be finite")
        m = b.shape[0]
        with np.errstate(all="ignore"):
            scale = float(np.max(np.abs(b))) ** m
            det = float(np.linalg.det(b))
        # Relative singularity test: |det| against the size det could have for entries of this magnitude.
        if not abs(det) > 16.0 * _EPS * scale:
            raise ValueError(f"B: singular or ill-conditioned (|det B| = {abs(det):.3g})")
        inv = np.linalg.inv(b)
        if not np.all(np.isfinite(inv)):
            raise ValueError("B: inverse is not finite")
        return b.copy(), inv

    def set_input_matrix(self, B) -> None:
        """Replace the nominal ``B`` (and ``B^-1``) for a state-dependent ``B(X)``; the state is kept.

        Validated like the constructor; on error nothing changes.
        """
        b = self._input_matrix_shape(B, self._m)
        self._b, self._b_inv = self._invert(b)

    # -- state ---------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the past: ``u = s = Psi_hat = 0``, no previous sample, no fault."""
        m = self._m
        self._u = np.zeros(m)
        self._s = np.zeros(m)
        self._psi = np.zeros(m)
        self._x_last = np.full(m, np.nan)  # undefined until primed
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
        self._fault_count += 1
        self._primed = False
        return self._u.copy()

    def step(self, x, xd) -> np.ndarray:
        """One sample of eq. 12 with the estimate of eq. 9/15.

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
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(xd))):
            return self._hold()
        with np.errstate(all="ignore"):  # overflow is caught below as a non-finite result
            e = x - xd[:, :n]
            c = self._c
            s = e[:, n - 1] + np.sum(c * e[:, : n - 1], axis=1)  # eq. 10 with C_{j,N-1} = 1
            xi = np.sum(c * e[:, 1:], axis=1)  # eq. 13
            sat = np.clip(s / self._eps, -1.0, 1.0)  # eq. 14
            w = -self._p * s - self._k * sat + xd[:, n] - xi  # eq. 12 without f and Psi_hat
            if self._primed:
                xhat = (x[:, n - 1] - self._x_last) / self.dt  # eq. 15 for x^(N)
                psi = xhat - self._b @ self._u  # eq. 9 with f = 0 (f cancels in eq. 12)
                bracket = w - xhat  # of the increment form u = u(t - dt) + B^-1 (w - xhat)
            else:
                psi = self._psi.copy()  # first step: 0; after a fault: the last committed estimate
                bracket = w - psi
            u = np.clip(self._b_inv @ (w - psi), self._u_min, self._u_max)
        if not (np.all(np.isfinite(bracket)) and np.all(np.isfinite(u))):
            return self._hold()
        self._u = u
        self._s = s
        self._psi = psi
        self._x_last = x[:, n - 1].copy()
        self._primed = True
        self._fault = False
        return u.copy()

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
    def M(self) -> int:
        """Number of coordinates (inputs)."""
        return self._m

    @property
    def N(self) -> int:
        """Order of each coordinate (``x^(N)`` is driven by ``u``)."""
        return self._n

    @property
    def s(self) -> np.ndarray:
        """Sliding variable of the last committed step (0 after reset)."""
        return self._s.copy()

    @property
    def perturbation(self) -> np.ndarray:
        """Perturbation estimate ``Psi_hat`` of the last committed step (0 after reset)."""
        return self._psi.copy()

    @property
    def u(self) -> np.ndarray:
        """Last output (the applied, clamped input; held through faults)."""
        return self._u.copy()

    @property
    def fault(self) -> bool:
        """True when the last step saw a non-finite input or result (its output was held)."""
        return self._fault

    @property
    def fault_count(self) -> int:
        """Faulted steps since the last reset()."""
        return self._fault_count
