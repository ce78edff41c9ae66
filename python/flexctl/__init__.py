"""flexctl: fixed-step discrete controllers for uncertain, flexible and hysteretic machines.

The C++17/Eigen core is header-only (``cpp/include/flexctl``) and bound as :mod:`flexctl._core`; its
controllers are importable from the package itself::

    from flexctl import ImpulseShaper, Smcpe, MirrorDescentIsm, TimeOptimalTrajectory, RepetitiveLearningSmc, Preisach, Cnia, Status, Result

(``Status`` and ``Result`` are the core's configuration outcome: a reason code and the name of the field at
fault.) Every controller also has a plain-numpy reference in :mod:`flexctl.reference` (and the trajectory a
pure-Python twin, :class:`flexctl.trajectory.TimeOptimalTrajectory`), written from the equations of the papers,
so that agreement between the two means something.

Methods: sliding mode control with perturbation estimation (SMCPE) after Jalili & Olgac (1998),
"Time-optimal/sliding mode control implementation for robust tracking of uncertain flexible structures",
Mechatronics 8, 121-142 (and Elmali & Olgac, 1992); impulse-train input shaping (Singer & Seering; ZV^n as the
proportional-plus-multiple-delay controller of Singh & Vadali, 1993; EI of Singhose et al., 1994/1997; MZV of
Singhose, Derezinski & Singer, 1996); time-optimal rest-to-rest trajectories (Jalili & Olgac 1998, eq. 23-25);
the classical Preisach hysteresis operator and its continuous numerical inversion, CNIA (Xu & Meckl, eq. 2).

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
  max_iterations=60)``. (The pure-Python trajectory twin samples in seconds and takes ``dt`` as a keyword
  only.)
* A rejected configuration raises ``ValueError`` whose message starts with the field's name and ``':'``; a
  value of the wrong type raises ``TypeError`` naming it.
"""

from __future__ import annotations

__version__ = "0.1.0"

_CORE_NAMES = ("ImpulseShaper", "Smcpe", "MirrorDescentIsm", "TimeOptimalTrajectory", "RepetitiveLearningSmc", "Preisach", "Cnia", "Status", "Result")
_CORE_NAMES += ("StateFeedback", "CommandTable")  # StateFeedback(A, B, C, K, L, u_min, u_max), CommandTable(table, dt, end)

__all__ = ["__version__", *_CORE_NAMES]


def __getattr__(name: str):
    # The compiled classes, imported on first use: the pure-Python parts (plants, shaping, reference, ...)
    # stay importable without the extension.
    if name in _CORE_NAMES:
        from . import _core

        value = getattr(_core, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flexctl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_CORE_NAMES))
