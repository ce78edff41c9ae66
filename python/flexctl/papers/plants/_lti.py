"""Exact zero-order-hold discretisation of a continuous LTI model."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.signal import cont2discrete

from ... import _validate as v


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) with Ad = exp(A dt), Bd = int_0^dt exp(A s) ds B (scipy.signal.cont2discrete, method "zoh").

    Raises ValueError naming ``dt`` when ``dt`` is not finite and > 0, or when the discretisation is not
    finite (``A dt`` too large for the matrix exponential).
    """
    dt = v.positive(dt, "dt")
    n, m = a.shape[0], b.shape[1]
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ad, bd, *_ = cont2discrete((a, b, np.zeros((1, n)), np.zeros((1, m))), dt, method="zoh")
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        raise ValueError(f"dt: the zero-order-hold discretisation failed at dt = {dt!r} ({exc})") from None
    if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))):
        raise ValueError(f"dt: the zero-order-hold discretisation is not finite at dt = {dt!r}")
    return ad, bd
