"""Fixed-step simulation: commands through plants, time as an integer step counter times dt."""

from __future__ import annotations

import numpy as np

from . import _validate as v


def time_vector(n: int, dt: float) -> np.ndarray:
    """t_k = k dt for k = 0..n-1 (computed from the integer index, never accumulated).

    Raises ValueError naming ``dt`` when the last time ``(n - 1) dt`` is not finite.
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
    plant : object with ``discretize(dt) -> (Ad, Bd)``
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
    ad, bd = plant.discretize(dt)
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


def peak_to_peak(y: np.ndarray) -> float:
    """max(y) - min(y) (0 for an empty array)."""
    y = np.asarray(y)
    return float(y.max() - y.min()) if y.size else 0.0
