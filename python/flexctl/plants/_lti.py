"""Exact zero-order-hold discretisation of a continuous LTI model."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.linalg import expm

from .. import _validate as v


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) with Ad = exp(A dt), Bd = int_0^dt exp(A s) ds B (one augmented matrix exponential).

    Raises ValueError naming ``dt`` when ``dt`` is not finite and > 0, or when the discretisation is not
    finite (``A dt`` too large for the matrix exponential).
    """
    dt = v.positive(dt, "dt")
    n, m = a.shape[0], b.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            e = expm(aug * dt)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        raise ValueError(f"dt: the zero-order-hold discretisation failed at dt = {dt!r} ({exc})") from None
    if not np.all(np.isfinite(e)):
        raise ValueError(f"dt: the zero-order-hold discretisation is not finite at dt = {dt!r}")
    return e[:n, :n], e[:n, n:]
