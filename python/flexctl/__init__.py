"""flexctl: fixed-step discrete controllers for uncertain, flexible and hysteretic machines.

The C++17/Eigen core is header-only (``cpp/include/flexctl``) and bound as :mod:`flexctl._core`; its
controllers, the rows of ``_core.CONTROLLERS`` (made from the C++ registry ``FLEXCTL_CONTROLLERS``), are
importable from the package itself::

    from flexctl import ImpulseShaper, Smcpe, TimeOptimalTrajectory, MirrorDescentIsm, RepetitiveLearningSmc
    from flexctl import Preisach, Cnia, StateFeedback, CommandTable, Status, Result

(``Status`` and ``Result`` are the core's configuration outcome: a reason code and the name of the field at
fault.) Every controller also has a plain-numpy reference of the same name in :mod:`flexctl.reference`
(``reference/<stem>.py``), written from the equations of the papers, so that agreement between the two means
something. The paper reproductions (their plants, the STM scanner study and the demos) are
:mod:`flexctl.papers`, which the library never imports.

Methods
-------
* ``ImpulseShaper``: impulse-train input shaping (Jalili & Olgac 1998, eq. 7; Singer & Seering 1990; ZV^n as the
  proportional-plus-multiple-delay controller of Singh & Vadali 1993; EI of Singhose, Seering & Singer 1994 and
  Singhose, Porter, Tuttle & Singer 1997; MZV of Singhose, Derezinski & Singer 1996), designed by
  :mod:`flexctl.shaping`.
* ``Smcpe``: sliding mode control with perturbation estimation after Jalili & Olgac (1998),
  "Time-optimal/sliding mode control implementation for robust tracking of uncertain flexible structures",
  Mechatronics 8, 121-142 (and Elmali & Olgac 1992).
* ``TimeOptimalTrajectory``: time-optimal rest-to-rest trajectories of the rigidised plant (Jalili & Olgac
  1998, eq. 23-25), optionally jerk-limited.
* ``MirrorDescentIsm``: the mirror-descent (average subgradient) integral sliding mode controller of Nazin,
  Alazki & Poznyak (2023), "Robust Tracking as Constrained Optimization by Uncertain Dynamic Plant: Mirror
  Descent Method and ASG-Version of Integral Sliding Mode Control", Mathematics 11(19), 4112, eq. 9-24.
* ``RepetitiveLearningSmc``: sliding-mode repetitive learning control with kernel transforms, "A Repetitive
  Learning Method Based on Sliding Mode for Robot Control", ASME J. Dyn. Syst. Meas. Control 122(1), 2000,
  eq. 36 and 40-46.
* ``Preisach``: the classical Preisach hysteresis operator in Mayergoyz's Everett-function form, as Xu & Meckl
  (the STM piezo-scanner paper, Fig. 1) adopt it; identified by :mod:`flexctl.hysteresis`.
* ``Cnia``: its continuous numerical inversion, CNIA (Xu & Meckl, eq. 2).
* ``StateFeedback``: discrete state feedback with a prediction observer, the feedback block of Xu & Meckl's
  closed loop (Fig. 8; Franklin, Powell & Workman 1998, sec. 8.1-8.2).
* ``CommandTable``: a command table played one row per sample, the feedforward of that loop (Xu & Meckl, Fig. 8,
  with the commands of eq. 6 and 14-19 from :mod:`flexctl.robust_shaping`).

The main functions, also exported here: ``for_system``, ``robust_time_optimal`` and ``energy_optimal``
(:mod:`flexctl.shaping`), ``modes`` and ``modes_from_psd`` (:mod:`flexctl.identify`), ``run_linear`` and
``run_closed_loop`` (:mod:`flexctl.sim`). The ranking of shapers for measured modes is
:func:`flexctl.shaping.recommend` (``flexctl.recommend`` is its module).

Conventions
-----------
* SI units, frequencies in rad/s, a fixed sample period in seconds, and time as an integer step counter times
  the period.
* One argument convention across constructors: the sample period is the keyword ``dt`` everywhere
  (controllers, plants' ``discretize(dt)``, simulations), the other keywords are the names of the controller's
  configuration fields, and the positional orders are fixed: ``Smcpe(dt, surface, P, k, eps, B, u_min,
  u_max)``, ``ImpulseShaper(amplitudes, times, dt)`` or ``ImpulseShaper(shaper, dt)`` (then ``rounding``),
  ``TimeOptimalTrajectory(distance, inertia, u_max, gamma=1.0, dt=1e-3, jerk_max=None)``,
  ``Preisach(everett, u_min, u_max, max_memory=None)``, ``Cnia(model, eps=None, rel_eps=None,
  max_iterations=60)``, ``StateFeedback(A, B, C, K, L, u_min, u_max)``, ``CommandTable(table, dt, end)``; the
  references take the same arguments.
* A rejected configuration raises ``ValueError`` whose message starts with the field's name and ``':'``; a
  value of the wrong type raises ``TypeError`` naming it.
"""

from __future__ import annotations

import importlib

from . import _core

__version__ = "0.1.0"

# The main functions, imported on first use (their modules load scipy; the controllers need only _core).
_FUNCTIONS = {
    "for_system": "shaping",
    "robust_time_optimal": "shaping",
    "energy_optimal": "shaping",
    "modes": "identify",
    "modes_from_psd": "identify",
    "run_linear": "sim",
    "run_closed_loop": "sim",
}

__all__ = ["__version__", *(cls.__name__ for _, cls in _core.CONTROLLERS), "Status", "Result", *_FUNCTIONS]

globals().update({cls.__name__: cls for _, cls in _core.CONTROLLERS})
Status = _core.Status
Result = _core.Result


def __getattr__(name: str):
    if name in _FUNCTIONS:
        value = getattr(importlib.import_module(f"{__name__}.{_FUNCTIONS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
