"""Plain-Python/numpy reference implementations, written from the equations.

One module per controller, named by its stem in :data:`flexctl._core.CONTROLLERS` (``reference/<stem>.py``),
holding the class of the core's name; this package exports exactly those classes. Each mirrors the API of its
:mod:`flexctl._core` counterpart but shares no code or algorithm structure with the C++ (for example, the
reference shaper interpolates an unbounded input history instead of running a precomputed FIR on a ring
buffer), so that agreement means something.
"""

from __future__ import annotations

import importlib

from .. import _core

__all__ = [cls.__name__ for _, cls in _core.CONTROLLERS]

for _stem, _cls in _core.CONTROLLERS:
    globals()[_cls.__name__] = getattr(importlib.import_module(f"{__name__}.{_stem}"), _cls.__name__)
del _stem, _cls
