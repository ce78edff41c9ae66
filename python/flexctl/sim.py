"""Fixed-step simulation: commands through plants, time as an integer step counter times dt."""

from __future__ import annotations

import numpy as np

from . import _validate as v
from .interop import discrete, discrete_matrices, is_system


def time_vector(n: int, dt: float) -> np.ndarray:
    """t_k = k dt for k = 0..n-1 (computed from the integer index, never accumulated).

    Parameters
    ----------
    n : int
        Number of samples, >= 0.
    dt : float
        Sample period, s, > 0.

    Returns
    -------
    ndarray, shape (n,)
        The times, s, float64.

    Raises
    ------
    TypeError
        ``n`` not an integer or ``dt`` not a real number.
    ValueError
        ``n`` < 0, ``dt`` not > 0, or the last time ``(n - 1) dt`` not finite; the message starts with the
        parameter's name.
    """
    n = v.integer(n, "n", 0)
    dt = v.positive(dt, "dt")
    if n > 1 and not np.isfinite(float(n - 1) * dt):
        raise ValueError(f"dt: the time vector overflows ({n - 1} steps of {dt!r} s)")
    return np.arange(n, dtype=np.float64) * dt


def run_linear(plant, u, dt: float, x0=None) -> np.ndarray:
    """Apply the sampled command ``u`` (held over each step) to a linear plant.

    Parameters
    ----------
    plant : object with ``discretize(dt) -> (Ad, Bd)``, or a python-control / scipy LTI system
        A discrete ``control.StateSpace``/``TransferFunction`` (or ``scipy.signal.dlti``) must have the sample
        period ``dt``; a continuous one is discretised by its library (zero-order hold). The states are those of
        the system's state-space realisation (:func:`flexctl.interop.discrete`).
    u : array_like, shape (n,) or (n, m)
        Input at t_k, held constant on [t_k, t_k + dt).
    dt : float
        Sample period, s.
    x0 : array_like, optional
        Initial state (zeros by default).

    Returns
    -------
    numpy.ndarray, shape (n + 1, nx)
        States at t_0 .. t_n.

    Raises
    ------
    ValueError
        Naming ``dt`` when the discretisation is not finite, ``u``/``x0`` when they are not finite or
        the response overflows.
    """
    if hasattr(plant, "discretize"):
        ad, bd = plant.discretize(dt)
    else:
        ad, bd = discrete(plant, dt)
    nx, nu = bd.shape
    uu = np.asarray(u, dtype=np.float64)
    if uu.ndim == 1:
        uu = uu[:, None]
    if uu.ndim != 2 or uu.shape[1] != nu:
        raise ValueError(f"u: expected shape (n,) or (n, {nu}), got {np.shape(u)}")
    if not np.all(np.isfinite(uu)):
        raise ValueError("u: must be finite")
    x = np.zeros(nx) if x0 is None else v.vector(x0, "x0", nx)
    out = np.empty((uu.shape[0] + 1, nx))
    out[0] = x
    with np.errstate(all="ignore"):
        for i in range(uu.shape[0]):
            x = ad @ x + bd @ uu[i]
            out[i + 1] = x
    if not np.all(np.isfinite(out)):
        raise ValueError("u: the response is not finite (the input or the initial state is too large for this plant)")
    return out


def run_closed_loop(controller, A, B, C, XD, x0=None, state_bound=np.inf):
    """Closed loop of a controller with a discrete LTI plant: per step k,
    ``y = C x_k`` (as the controller's (M, N) derivatives), ``u_k = controller.step(y, XD[k])``,
    ``x_{k+1} = A x_k + B u_k``.

    A :class:`flexctl._core.Smcpe` runs the loop in C++ (:meth:`~flexctl._core.Smcpe.run_linear_plant`);
    any other controller with ``M``, ``N`` and ``step(x, xd)`` (for example :class:`flexctl.reference.Smcpe`)
    runs the same loop here, in Python: the reference loop. The controller's state (fault flag and count
    included) carries over as with repeated ``step()`` calls.

    Parameters
    ----------
    controller : flexctl._core.Smcpe or an object with ``M``, ``N`` and ``step(x, xd)``
    A : array_like, shape (nx, nx), or a discrete python-control / scipy LTI system
        Discrete state matrix. A discrete system stands for its realisation ``(A, B, C)`` (its ``D`` must be
        zero: the measurement is taken before the input of the step); pass ``B = C = None`` with it.
    B : array_like, shape (nx, M) (or (nx,) when M = 1)
        Discrete input matrix.
    C : array_like, shape (M*N, nx)
        Measurement; row ``j*N + i`` is derivative i of coordinate j.
    XD : array_like, shape (T, M, N+1) (or (T, N+1) when M = 1)
        Desired derivatives 0..N per step.
    x0 : array_like, shape (nx,), optional
        Initial state (zeros by default).
    state_bound : float
        Divergence bound (>= 0): once some ``|x_{k+1}|`` exceeds it or is not finite the run stops and
        ``states[k+1:]``, ``U[k+1:]`` are NaN.

    Returns
    -------
    states : numpy.ndarray, shape (T+1, nx)
    U : numpy.ndarray, shape (T, M)

    Raises
    ------
    TypeError, ValueError
        Naming the parameter (``A``, ``B``, ``C``, ``XD``, ``x0``, ``state_bound``).
    """
    if is_system(A):
        if B is not None or C is not None:
            raise TypeError("B: with a system as A, B and C come from the system; pass B=None, C=None")
        A, B, C, D = discrete_matrices(A, "A")
        if np.any(D):
            raise ValueError("A: the system has a direct feedthrough D != 0; the loop measures before the input")
    fast = getattr(controller, "run_linear_plant", None)
    if fast is not None:
        return fast(A, B, C, XD, x0, state_bound)
    m, n = int(controller.M), int(controller.N)
    a, b, c, xd, x, bound = _closed_loop_args(m, n, A, B, C, XD, x0, state_bound)
    T, nx = xd.shape[0], a.shape[0]
    states = np.empty((T + 1, nx))
    U = np.empty((T, m))
    states[0] = x
    step = controller.step
    # The products are summed in index order (column by column), as the C++ loop sums them, rather than
    # with BLAS: a _core.Smcpe gives bitwise the same run through either loop (unless the extension was
    # built to contract a*b + c into FMAs, e.g. -march=native; then they agree to rounding).
    a_cols, b_cols, c_cols = ([p[:, j].copy() for j in range(p.shape[1])] for p in (a, b, c))

    def dot(cols, z):
        acc = cols[0] * z[0]
        for j in range(1, len(cols)):
            acc += cols[j] * z[j]
        return acc

    with np.errstate(all="ignore"):
        for k in range(T):
            U[k] = step(dot(c_cols, x).reshape(m, n), xd[k])
            x = dot(a_cols, x) + dot(b_cols, U[k])
            states[k + 1] = x
            if not (np.all(np.isfinite(x)) and np.all(np.abs(x) <= bound)):  # diverged: stop
                states[k + 1 :] = np.nan
                U[k + 1 :] = np.nan
                break
    return states, U


def _closed_loop_args(m, n, A, B, C, XD, x0, state_bound):
    """The checks of run_closed_loop's Python loop (the same rules as Smcpe.run_linear_plant)."""
    for name, val in (("A", A), ("B", B), ("C", C)):
        if val is None:
            raise TypeError(f"{name}: required argument missing")
    a = v.real_array(A, "A")
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] < 1:
        raise ValueError(f"A: expected a square (nx, nx) array with nx >= 1, got shape {a.shape}")
    nx = a.shape[0]
    b = v.real_array(B, "B")
    if m == 1 and b.shape == (nx,):
        b = b.reshape(nx, 1)
    if b.shape != (nx, m):
        raise ValueError(f"B: expected shape ({nx}, {m}) (nx from A), got shape {b.shape}")
    c = v.real_array(C, "C")
    if c.shape != (m * n, nx):
        raise ValueError(f"C: expected shape ({m * n}, {nx}) (M*N rows in (M, N) order, nx from A), got shape {c.shape}")
    x = np.zeros(nx)
    if x0 is not None:
        x = v.real_array(x0, "x0")
        if x.shape != (nx,):
            raise ValueError(f"x0: expected shape ({nx},) (nx from A), got shape {x.shape}")
    if isinstance(state_bound, (bool, np.bool_)) or not isinstance(state_bound, (int, float, np.integer, np.floating)):
        if not (isinstance(state_bound, np.ndarray) and state_bound.ndim == 0 and state_bound.dtype.kind in "iuf"):
            raise TypeError(f"state_bound: expected a real number, got {type(state_bound).__name__}")
    bound = float(state_bound)
    if not bound >= 0.0:
        raise ValueError(f"state_bound: expected >= 0 (inf: no bound), got {bound!r}")
    if XD is None:
        raise TypeError("XD: required argument missing")
    xd = v.real_array(XD, "XD")
    if m == 1 and xd.ndim == 2:
        xd = xd.reshape(xd.shape[0], 1, xd.shape[1])
    if xd.ndim != 3 or xd.shape[1:] != (m, n + 1):
        raise ValueError(f"XD: expected shape (T, {m}, {n + 1}), got shape {np.shape(XD)}")
    return a, b, c, xd, x, bound


def peak_to_peak(y: np.ndarray) -> float:
    """max(y) - min(y) (0 for an empty array).

    Parameters
    ----------
    y : array_like
        Samples, any shape (all elements are taken).

    Returns
    -------
    float
        The peak-to-peak range, 0.0 when ``y`` is empty.
    """
    y = np.asarray(y)
    return float(y.max() - y.min()) if y.size else 0.0
