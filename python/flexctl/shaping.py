"""Input shaping: impulse-train shapers, their designs, and the design tools built on them.

* The :class:`Shaper` and its closed-form designs (Jalili & Olgac 1998, sec. 2.2; Singh & Vadali 1993;
  Singhose et al. 1994/1996/1997): ``zv``, ``zvd``, ``zvdd``, ``zvddd``, ``zv_n``, ``mzv``, ``ei``, ``ei2``,
  ``ei3``, ``custom``, ``convolve``, and their robustness measures ``residual_vibration`` and
  ``insensitivity`` (written in :mod:`flexctl._shapers`, whose docstring states the designs).
* ``for_system``: one design per lightly damped pole pair of a python-control or scipy system, convolved
  (:func:`flexctl.interop.for_system`, extra ``flexctl[control]``).
* ``recommend``: the designs ranked for measured modes under a frequency uncertainty
  (:func:`flexctl.recommend.recommend`).
* ``robust_time_optimal``, ``energy_optimal``, ``least_squares_residual`` and ``RobustModel``: commands shaped
  for a discrete LTI plant (Xu & Meckl, eq. 3-6 and 14-19; :mod:`flexctl.robust_shaping`).

This module only gathers them: each of those modules builds on :mod:`flexctl._shapers`, none imports this one.
"""

from __future__ import annotations

from . import _shapers
from ._shapers import *  # noqa: F403  (the Shaper and its designs: _shapers.__all__)
from .interop import for_system
from .recommend import recommend
from .robust_shaping import RobustModel, energy_optimal, least_squares_residual, robust_time_optimal

__all__ = [*_shapers.__all__, "for_system", "recommend", "robust_time_optimal", "energy_optimal",
           "least_squares_residual", "RobustModel"]
