"""Argument checks that raise ValueError/TypeError naming the parameter."""

from __future__ import annotations

import math
import numbers

import numpy as np


# What numpy would read as numbers but the core's binding does not: the same TypeError here.
_NEVER_REAL = (type(None), bool, np.bool_, str, bytes, bytearray, memoryview, complex)


def _python_int(value, name: str) -> float:
    """A Python int of any size as a float64, as the binding reads it (ValueError when none is that large)."""
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{name}: integer too large for a float64") from None


def real_number(value, name: str) -> float:
    """A real scalar as a float (NaN and Inf included); bool and non-numbers are TypeErrors naming it."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    if isinstance(value, int):
        return _python_int(value, name)
    return float(value)


def real(value, name: str) -> float:
    """A finite real scalar."""
    v = real_number(value, name)
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    return v


def scalar(value, name: str, array_error: type = ValueError) -> float:
    """A real scalar read like the bindings read one (NaN and Inf kept, for the caller's check); an array is
    ``array_error`` (the Smcpe/MirrorDescentIsm/RepetitiveLearningSmc bindings raise ValueError, StateFeedback's
    TypeError) and a non-number a TypeError, both naming ``name``."""
    a = real_array(value, name)
    if a.ndim != 0:
        if array_error is TypeError:
            raise TypeError(f"{name}: expected a real number, got an array of shape {a.shape}")
        raise array_error(f"{name}: expected a scalar, got shape {a.shape}")
    return float(a)


def positive(value, name: str) -> float:
    v = real(value, name)
    if v <= 0.0:
        raise ValueError(f"{name}: must be > 0, got {v}")
    return v


def damping(value, name: str = "zeta") -> float:
    v = real(value, name)
    if not 0.0 <= v < 1.0:
        raise ValueError(f"{name}: must lie in [0, 1), got {v}")
    return v


def open_unit(value, name: str) -> float:
    v = real(value, name)
    if not 0.0 < v < 1.0:
        raise ValueError(f"{name}: must lie in (0, 1), got {v}")
    return v


def integer(value, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    v = int(value)
    if v < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {v}")
    return v


def real_array(value, name: str) -> np.ndarray:
    """float64 copy of ints/floats; bool, complex, object and strings are TypeErrors naming the parameter."""
    if isinstance(value, _NEVER_REAL):
        raise TypeError(f"{name}: expected real numbers, got {type(value).__name__}")
    if isinstance(value, int):  # any size, as the binding reads it (numpy makes an object array of 2**64)
        return np.array(_python_int(value, name))
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected real numbers") from exc
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{name}: expected real numbers, got dtype {raw.dtype}")
    return np.array(raw, dtype=np.float64)


def vector(value, name: str, length: int | None = None) -> np.ndarray:
    """A finite 1-D float64 array (a copy)."""
    a = real_array(value, name)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {a.shape}")
    if length is not None and a.size != length:
        raise ValueError(f"{name}: expected length {length}, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite")
    return a


def frequencies(value, name: str = "wn") -> np.ndarray:
    """Positive finite frequencies, any shape."""
    a = real_array(value, name)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite")
    if np.any(a <= 0.0):
        raise ValueError(f"{name}: must be > 0")
    return a


def blame(values: dict, defaults: dict) -> str:
    """The parameter to name when a combination gives a non-finite result: the one farthest, in ratio, from
    its usual (default) value. ``values`` and ``defaults`` map names to positive floats."""

    def distance(name: str) -> float:
        x, d = float(values[name]), float(defaults[name])
        if not (x > 0.0 and math.isfinite(x)):
            return math.inf
        return abs(math.log(x) - math.log(d))

    return max(values, key=distance)


def all_finite(*arrays) -> bool:
    """True when every entry of every argument is a finite number."""
    return all(bool(np.all(np.isfinite(np.asarray(a, dtype=np.float64)))) for a in arrays)
