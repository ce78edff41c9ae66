r"""Reference discrete state feedback with a prediction observer, plain Python/numpy.

The feedback block of the closed loop of Xu & Meckl (the STM piezo-scanner paper, robust time-optimal command
shaping with hysteresis compensation, **Fig. 8**): a pole-placement state feedback around the
hysteresis-compensated plant, with the shaped time-optimal command as feedforward ``u_ff`` and the state of the
design model driven by that command as the nominal state ``x_ref``. The states are reconstructed by the
*prediction estimator* of Franklin, Powell & Workman (1998), *Digital Control of Dynamic Systems*, 3rd ed.,
sec. 8.2 (the estimate of ``x(k+1)`` from the measurement ``y(k)``; the "current estimator" that also uses
``y(k+1)`` is not the one used here), and the gains come from pole placement (their sec. 8.1-8.2; in Python,
``scipy.signal.place_poles`` on ``(A, B)`` for ``K`` and on ``(A', C')`` for ``L'``).

Written from the equations, independently of the compiled core; agreement of the two is the test that matters.

Law (one sample, observer form)
-------------------------------
::

    u      = clamp(u_ff - K (x_hat - x_ref), u_min, u_max)          (componentwise)
    x_next = A x_hat + B u + L (y - C x_hat)

With exact measurements ``y = C x`` of the plant ``x(k+1) = A x(k) + B u(k)`` the estimation error
``e = x - x_hat`` obeys ``e(k+1) = (A - L C) e(k)``, whatever ``u`` is, because the observer is fed the
*clamped* input that was actually applied: the saturation does not disturb the estimate. With ``x_hat = x``
(the measured-state form, :meth:`StateFeedback.step_state`) and no saturation the loop is
``x(k+1) = (A - B K) x(k) + B (u_ff + K x_ref)``: the poles of ``A - B K`` are the placed ones, and when
``x_ref`` is the state of the model driven by ``u_ff`` the tracking error ``x - x_ref`` obeys
``(A - B K)`` alone (the separation principle gives the ``2 NX`` poles of the observer form as those of
``A - B K`` and ``A - L C``).

Arithmetic (the order the compiled core follows too)
----------------------------------------------------
Every matrix-vector product is a plain sum in index order, ``(M v)_i = sum_{j=0}^{n-1} M_ij v_j`` accumulated
from ``j = 0``; the expressions are evaluated left to right as written: ``u_i = u_ff_i - (K d)_i`` with
``d = x_hat - x_ref``, and ``x_next_i = ((A x_hat)_i + (B u)_i) + (L r)_i`` with ``r = y - C x_hat``.
``clamp(v, lo, hi) = min(max(v, lo), hi)``.

Bound and faults
----------------
``BOUND = sqrt(DBL_MAX) / 64`` (:data:`BOUND`) caps every matrix entry (configuration), every input component and
every committed state component. ``BOUND^2 = DBL_MAX / 4096``: sums of up to a thousand products of two such
numbers cannot overflow, so ``u`` is always finite when the inputs are within the bound (``x_next`` can still
overflow, through ``B u`` with unbounded limits or ``L`` times a huge innovation: then the step faults). A step
commits only when every input component is finite with ``|.| <= BOUND`` and every component of ``x_next`` is too;
otherwise it is a **fault**: the held last output is returned (``clamp(0, u_min, u_max)`` before the first good
step), ``x_hat`` and ``k`` do not change, :attr:`~StateFeedback.fault` is set and :attr:`~StateFeedback.fault_count`
incremented (saturating at 2^32 - 1). The next good step clears the flag. :meth:`StateFeedback.step_state` checks
its inputs only (the new estimate *is* the input ``x``).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from .. import _validate as v
from .._contract import COUNT_MAX, Faults, reject

#: Bound on matrix entries, inputs and committed states: ``sqrt(DBL_MAX) / 64``.
BOUND = math.sqrt(sys.float_info.max) / 64.0

#: The step counter ``k`` saturates here (a 64-bit counter in the core).
K_MAX = 2**64 - 1

#: Config field names, in the order the checks are made (the first failure is reported; u_min and u_max are one
#: check, ``u_min < u_max``, reported for ``u_max``).
FIELDS = ("A", "B", "C", "K", "L", "u_min", "u_max")

_RULES = {
    "A": "every entry finite with |a| <= sqrt(DBL_MAX)/64; shape (NX, NX)",
    "B": "every entry finite with |a| <= sqrt(DBL_MAX)/64; shape (NX, NU)",
    "C": "every entry finite with |a| <= sqrt(DBL_MAX)/64; shape (NY, NX)",
    "K": "every entry finite with |a| <= sqrt(DBL_MAX)/64; shape (NU, NX)",
    "L": "every entry finite with |a| <= sqrt(DBL_MAX)/64; shape (NX, NY)",
    "u_min": "finite, u_min < u_max",
    "u_max": "finite",
}


def _scalar(value, name: str) -> float:
    return v.scalar(value, name, TypeError)


def _matrix(value, name: str, vector_as: str | None) -> np.ndarray:
    """A 2-D float64 copy. A 1-D array is a column (``vector_as="column"``) or a row (``"row"``); ``None``: 2-D only.
    Scalars are refused (a 1 x 1 matrix is written ``[[a]]``, or ``[a]`` for B, C, K, L)."""
    a = v.real_array(value, name)
    if a.ndim == 1 and vector_as is not None:
        a = a.reshape(-1, 1) if vector_as == "column" else a.reshape(1, -1)
    if a.ndim != 2:
        want = "a 2-D array" if vector_as is None else "a 1-D or 2-D array"
        raise ValueError(f"{name}: expected {want}, got shape {a.shape}")
    return a


def _clamp(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


def _times(m: list, x: list) -> list:
    """``m x`` as plain sums in index order (``m`` a list of rows)."""
    out = []
    for row in m:
        acc = 0.0
        for mij, xj in zip(row, x):
            acc += mij * xj
        out.append(acc)
    return out


def _within(x: list) -> bool:
    """Every component finite with ``|.| <= BOUND`` (``not <=`` is also true for NaN)."""
    for xi in x:
        if not abs(xi) <= BOUND:
            return False
    return True


class StateFeedback(Faults):
    r"""Discrete state feedback ``u = u_ff - K (x_hat - x_ref)`` with a prediction observer (Xu & Meckl, Fig. 8;
    Franklin, Powell & Workman 1998, sec. 8.2).

    See the module docstring for the law, the order of the arithmetic and the fault rule.

    Parameters
    ----------
    A : array_like, shape (NX, NX)
        Discrete plant (design) matrix; fixes ``NX`` (always 2-D: ``[[a]]`` when ``NX = 1``).
    B : array_like, shape (NX, NU) or (NX,)
        Input matrix; fixes ``NU`` (a 1-D ``B`` is one column, ``NU = 1``).
    C : array_like, shape (NY, NX) or (NX,)
        Output matrix; fixes ``NY`` (a 1-D ``C`` is one row, ``NY = 1``).
    K : array_like, shape (NU, NX) or (NX,)
        State-feedback gain (a 1-D ``K`` is one row); e.g. ``place_poles(A, B, poles).gain_matrix``.
    L : array_like, shape (NX, NY) or (NX,)
        Prediction-observer gain (a 1-D ``L`` is one column); e.g. ``place_poles(A.T, C.T, poles).gain_matrix.T``.
        ``L = 0`` makes the observer a pure model simulation.
    u_min, u_max : float
        Limits applied to every input component; both finite (a NaN or an infinity is ``NotFinite`` naming its
        side) and ``u_min < u_max`` (else ``NotOrdered``, reported for ``u_min``). Default
        ``-sys.float_info.max``, ``sys.float_info.max``: no limit.

    Every matrix entry must be finite (else ``NotFinite`` naming the matrix) with ``|a| <= BOUND`` (else
    ``OutOfRange``). The shapes are checked first, in the order A, B, C, K, L (an inconsistent one is a ValueError
    naming the later matrix), then the entries in the same order, then the limits, u_min, u_max and
    ``u_min < u_max``. The compiled core's binding caps the sizes
    (``NX <= 8``, ``NU <= 2``, ``NY <= 2``); the reference takes any size.

    Raises
    ------
    ValueError
        A parameter of the wrong shape or out of range; the message starts with its name and ``':'`` (a
        :class:`flexctl._contract.ConfigError` with ``.field`` and ``.status`` for a rejected value).
    TypeError
        A parameter that is not made of real numbers (or an array for ``u_min``/``u_max``).
    """

    def __init__(self, A, B, C, K, L, u_min=-sys.float_info.max, u_max=sys.float_info.max):
        # Types and shapes first (A fixes NX, B fixes NU, C fixes NY), then the values in the Config's order.
        a = _matrix(A, "A", None)
        b = _matrix(B, "B", "column")
        c = _matrix(C, "C", "row")
        k = _matrix(K, "K", "row")
        l_ = _matrix(L, "L", "column")
        lo = _scalar(u_min, "u_min")
        hi = _scalar(u_max, "u_max")
        if a.shape[0] != a.shape[1] or a.shape[0] < 1:
            raise ValueError(f"A: expected a square (NX, NX) array, got shape {a.shape}")
        nx = a.shape[0]
        if b.shape[0] != nx or b.shape[1] < 1:
            raise ValueError(f"B: expected shape ({nx}, NU) or ({nx},), got shape {b.shape}")
        nu = b.shape[1]
        if c.shape[1] != nx or c.shape[0] < 1:
            raise ValueError(f"C: expected shape (NY, {nx}) or ({nx},), got shape {c.shape}")
        ny = c.shape[0]
        if k.shape != (nu, nx):
            raise ValueError(f"K: expected shape ({nu}, {nx})" + (f" or ({nx},)" if nu == 1 else "")
                             + f", got shape {k.shape}")
        if l_.shape != (nx, ny):
            raise ValueError(f"L: expected shape ({nx}, {ny})" + (f" or ({nx},)" if ny == 1 else "")
                             + f", got shape {l_.shape}")
        for name, m in (("A", a), ("B", b), ("C", c), ("K", k), ("L", l_)):
            if not np.all(np.isfinite(m)):
                raise reject(name, "NotFinite", _RULES[name])
            if not np.all(np.abs(m) <= BOUND):
                raise reject(name, "OutOfRange", _RULES[name])
        for name, x in (("u_min", lo), ("u_max", hi)):
            if not math.isfinite(x):
                raise reject(name, "NotFinite", _RULES[name])
        if not lo < hi:
            raise reject("u_min", "NotOrdered", _RULES["u_min"], f"u_min = {lo!r}, u_max = {hi!r}")

        self._nx, self._nu, self._ny = nx, nu, ny
        self._A, self._B, self._C, self._K, self._L = a, b, c, k, l_
        # rows as lists of Python floats: the arithmetic below is IEEE double, one operation at a time
        self._a, self._b, self._c = a.tolist(), b.tolist(), c.tolist()
        self._k_gain, self._l = k.tolist(), l_.tolist()
        self._u_min, self._u_max = lo, hi
        self.reset()

    # -- state ---------------------------------------------------------------------------------------------
    def reset(self, x0=None) -> None:
        """``x_hat = x0`` (zeros when None), ``k = 0``, no fault, ``fault_count = 0``, held ``u = clamp(0)``.

        ``x0`` must have length ``NX`` with every entry finite and ``|.| <= BOUND`` (ValueError/TypeError starting
        with ``x0`` otherwise; nothing changes then).
        """
        if x0 is None:
            x = [0.0] * self._nx
        else:
            x = self._vector(x0, "x0", self._nx)
            if not _within(x):
                raise ValueError(f"x0: every entry must be finite with |x| <= {BOUND!r}")
        self._x = x
        self._k = 0
        self._u = [_clamp(0.0, self._u_min, self._u_max)] * self._nu
        self._fault = False
        self._fault_count = 0

    @staticmethod
    def _vector(value, name: str, n: int) -> list:
        a = v.real_array(value, name)
        if a.ndim == 0 and n == 1:
            a = a.reshape(1)
        if a.shape != (n,):
            raise ValueError(f"{name}: expected shape ({n},), got shape {a.shape}")
        return [float(x) for x in a]

    def _hold(self) -> np.ndarray:
        self._fault = True
        self._fault_count = min(self._fault_count + 1, COUNT_MAX)
        return np.array(self._u)

    def _control(self, x: list, x_ref: list, u_ff: list) -> list:
        """``clamp(u_ff - K (x - x_ref))``, componentwise."""
        d = [xi - ri for xi, ri in zip(x, x_ref)]
        kd = _times(self._k_gain, d)
        return [_clamp(fi - ki, self._u_min, self._u_max) for fi, ki in zip(u_ff, kd)]

    def _commit(self, x_next: list, u: list) -> np.ndarray:
        self._x = x_next
        self._u = u
        self._k = min(self._k + 1, K_MAX)
        self._fault = False
        return np.array(u)

    def step(self, y, x_ref, u_ff) -> np.ndarray:
        """One sample of the observer form (see the module docstring).

        Parameters
        ----------
        y : array_like, shape (NY,)
            Measured output ``y(k)`` (a scalar when ``NY = 1``).
        x_ref : array_like, shape (NX,)
            Nominal (reference) state ``x_ref(k)``.
        u_ff : array_like, shape (NU,)
            Feedforward input ``u_ff(k)`` (a scalar when ``NU = 1``).

        Returns
        -------
        ndarray, shape (NU,)
            The clamped input to apply (the held previous one on a fault).
        """
        y = self._vector(y, "y", self._ny)
        r = self._vector(x_ref, "x_ref", self._nx)
        f = self._vector(u_ff, "u_ff", self._nu)
        if not (_within(y) and _within(r) and _within(f)):
            return self._hold()
        x = self._x
        u = self._control(x, r, f)
        # Python float products and sums overflow to inf (or NaN) without raising: the check below catches them.
        ax = _times(self._a, x)
        bu = _times(self._b, u)
        cx = _times(self._c, x)
        innov = [yi - ci for yi, ci in zip(y, cx)]
        lr = _times(self._l, innov)
        x_next = [(ai + bi) + li for ai, bi, li in zip(ax, bu, lr)]
        if not _within(x_next):
            return self._hold()
        return self._commit(x_next, u)

    def step_state(self, x, x_ref, u_ff) -> np.ndarray:
        """One sample with measured states: ``u = clamp(u_ff - K (x - x_ref))``, then ``x_hat = x``.

        Parameters
        ----------
        x : array_like, shape (NX,)
            Measured state.
        x_ref : array_like, shape (NX,)
            Nominal state.
        u_ff : array_like, shape (NU,)
            Feedforward input.

        Returns
        -------
        ndarray, shape (NU,)
            The clamped input (the held previous one when an input is non-finite or above :data:`BOUND`).
        """
        x = self._vector(x, "x", self._nx)
        r = self._vector(x_ref, "x_ref", self._nx)
        f = self._vector(u_ff, "u_ff", self._nu)
        if not (_within(x) and _within(r) and _within(f)):
            return self._hold()
        return self._commit(x, self._control(x, r, f))

    def run(self, Y, XR, UFF) -> np.ndarray:
        """Repeated :meth:`step` over records ``Y`` (T, NY), ``XR`` (T, NX), ``UFF`` (T, NU); returns (T, NU).

        A 1-D ``Y`` or ``UFF`` of length T is read as (T, 1) when ``NY = 1`` or ``NU = 1``. The state carries over.
        """
        names = ("Y", "XR", "UFF")
        widths = (self._ny, self._nx, self._nu)
        arrs = []
        for value, name, w in zip((Y, XR, UFF), names, widths):
            a = v.real_array(value, name)
            if a.ndim == 1 and w == 1:
                a = a.reshape(-1, 1)
            if a.ndim != 2 or a.shape[1] != w:
                raise ValueError(f"{name}: expected shape (T, {w}), got shape {a.shape}")
            if arrs and a.shape[0] != arrs[0].shape[0]:
                raise ValueError(f"{name}: expected {arrs[0].shape[0]} samples like Y, got {a.shape[0]}")
            arrs.append(a)
        out = np.empty((arrs[0].shape[0], self._nu))
        for i in range(out.shape[0]):
            out[i] = self.step(arrs[0][i], arrs[1][i], arrs[2][i])
        return out

    # -- read-only views ---------------------------------------------------------------------------------
    @property
    def config(self) -> dict:
        """The configuration in force, keyed by the Config field names (matrices as 2-D copies)."""
        return {"A": self._A.copy(), "B": self._B.copy(), "C": self._C.copy(), "K": self._K.copy(),
                "L": self._L.copy(), "u_min": self._u_min, "u_max": self._u_max}

    @property
    def bound(self) -> float:
        """:data:`BOUND`, ``sqrt(DBL_MAX) / 64``: the largest ``|entry|``, ``|input|`` and ``|state|`` accepted."""
        return BOUND

    @property
    def x_hat(self) -> np.ndarray:
        """The state estimate: the prediction of ``x(k)`` the next :meth:`step` uses (``x0`` after reset)."""
        return np.array(self._x)

    @property
    def u(self) -> np.ndarray:
        """The last output (held through faults; ``clamp(0, u_min, u_max)`` after reset)."""
        return np.array(self._u)

    @property
    def k(self) -> int:
        """Committed steps since the last reset()."""
        return self._k

    @property
    def nx(self) -> int:
        return self._nx

    @property
    def nu(self) -> int:
        return self._nu

    @property
    def ny(self) -> int:
        return self._ny
