"""python-control and scipy interop (the extra ``flexctl[control]``).

* :func:`for_system`: a command shaper for every lightly damped pole pair of a ``control.TransferFunction`` /
  ``control.StateSpace`` or a scipy LTI (``scipy.signal.lti``/``dlti`` in any of their three forms), one shaper
  per mode, several modes convolved (:func:`flexctl.shaping.convolve`). Published as
  ``flexctl.shaping.for_system``.
* :func:`modes`: those pole pairs as ``(wn, zeta)``.
* :func:`state_space`: the ``control.StateSpace`` every plant's ``linear()`` returns.
* :func:`discrete`: the ``(Ad, Bd)`` of such a system at a sample period, which is how :func:`flexctl.sim.run_linear`
  takes a python-control (or scipy) system as a plant.

Nothing here discretises, places poles or computes frequency responses itself: the zero-order hold of a
continuous system is ``control.c2d(sys, dt, "zoh")`` (or scipy's ``lti.to_discrete``), and for pole placement or
Bode data use ``control.place`` and ``control.frequency_response`` on the systems the plants return. A
discrete system's poles are mapped to the s-plane as ``s = log(z) / dt``, the same map ``control``'s ``damp()``
uses, so a mode's ``(wn, zeta)`` does not depend on whether the system was given continuous or discrete.

python-control is imported only when a function needs it; without it they raise ImportError naming the extra.
"""

from __future__ import annotations

import math

import numpy as np

from . import _shapers
from . import _validate as v

__all__ = ["for_system", "modes", "state_space", "discrete", "discrete_matrices", "is_system", "require_control"]

#: The shaper designs :func:`for_system` accepts (functions of :mod:`flexctl.shaping` taking ``(wn, zeta, ...)``).
KINDS = ("zv", "zvd", "zvdd", "zvddd", "mzv", "ei", "ei2", "ei3")


def require_control(what: str = "this function"):
    """The ``control`` module, or ImportError naming the extra ``flexctl[control]``.

    Parameters
    ----------
    what : str, optional
        What needs python-control, the start of the ImportError's message.

    Returns
    -------
    module
        The imported ``control`` module.

    Raises
    ------
    ImportError
        python-control is not installed; the message says ``pip install 'flexctl[control]'``.
    """
    try:
        import control
    except ImportError:
        raise ImportError(f"{what} needs python-control: install the extra flexctl[control] "
                          "(pip install 'flexctl[control]')") from None
    return control


def _is_control(sys) -> bool:
    """A python-control LTI system, recognised without importing python-control."""
    return any(c.__module__.split(".")[0] == "control" and c.__name__ == "LTI" for c in type(sys).__mro__)


def _is_scipy(sys) -> bool:
    return any(c.__module__ == "scipy.signal._ltisys" and c.__name__ == "LinearTimeInvariant"
               for c in type(sys).__mro__)


def is_system(obj) -> bool:
    """Whether ``obj`` is a python-control or scipy LTI system (checked without importing python-control).

    Parameters
    ----------
    obj : object
        Anything.

    Returns
    -------
    bool
        True for an instance of a subclass of ``control.LTI`` or of scipy's ``LinearTimeInvariant``
        (``scipy.signal.lti`` / ``dlti`` in any form).
    """
    return _is_control(obj) or _is_scipy(obj)


def _sample_time(sys, name: str) -> float | None:
    """None for a continuous system, the sample period of a discrete one."""
    if _is_control(sys):
        if not sys.isdtime():
            return None
        if sys.dt is True:
            raise ValueError(f"{name}: a discrete system with an unspecified sample time (dt=True); give it one")
        return float(sys.dt)
    dt = getattr(sys, "dt", None)
    return None if dt is None else float(dt)


def _s_plane_poles(sys, name: str = "sys") -> tuple[np.ndarray, np.ndarray]:
    if hasattr(sys, "linear") and callable(sys.linear) and not (_is_control(sys) or _is_scipy(sys)):
        sys = sys.linear()  # a flexctl plant
    if _is_control(sys):
        p = np.asarray(sys.poles(), dtype=complex)
    elif _is_scipy(sys):
        # a scipy StateSpace's .poles goes through a transfer function (ill-conditioned); its A's eigenvalues do not
        p = np.linalg.eigvals(np.asarray(sys.A, dtype=np.float64)) if hasattr(sys, "A") else sys.poles
        p = np.asarray(p, dtype=complex)
    else:
        raise TypeError(f"{name}: expected a control.TransferFunction/StateSpace, a scipy.signal lti/dlti or a "
                        f"flexctl plant, got {type(sys).__name__}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: the system's poles are not finite")
    # The upper member of each complex pair; in the z-plane Im z > 0 maps to 0 < Im s < pi/dt, and a pole on the
    # negative real axis (Im z = 0) has no continuous counterpart.
    upper = p.imag > 0.0
    dt = _sample_time(sys, name)
    if dt is not None:
        with np.errstate(divide="ignore"):
            p = np.log(p) / dt  # z = exp(s dt); z = 0 maps to -inf (no dynamics), dropped by the caller
    return p, upper


def modes(sys, zeta_max: float = 0.3, rtol: float = 1e-6) -> list[tuple[float, float]]:
    """The lightly damped pole pairs of ``sys`` as ``(wn, zeta)``, ascending in ``wn``.

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace, scipy.signal.lti or dlti, or a flexctl plant
        Continuous or discrete (a discrete pole ``z`` is read as ``s = log(z) / dt``). A plant stands for its
        ``linear()``.
    zeta_max : float
        A pole pair ``wn (-zeta +- j sqrt(1 - zeta^2))`` counts when ``0 <= zeta <= zeta_max`` (in [0, 1)).
        Real poles (rigid-body, first-order lags), unstable pairs and a discrete system's poles on the negative
        real axis (no continuous counterpart) never count.
    rtol : float
        Pairs whose ``wn`` and ``zeta`` agree to this relative tolerance are one mode (a repeated pole, or the
        same mode seen through several outputs of a realisation).

    Returns
    -------
    list of (float, float)
        ``(wn, zeta)``, wn in rad/s.
    """
    zeta_max = v.real(zeta_max, "zeta_max")
    if not 0.0 <= zeta_max < 1.0:
        raise ValueError(f"zeta_max: must be in [0, 1), got {zeta_max!r}")
    rtol = v.positive(rtol, "rtol")
    s, upper = _s_plane_poles(sys)
    wn = np.abs(s)
    keep = upper & np.isfinite(s) & (wn > 0.0)
    out: list[tuple[float, float]] = []
    for w, z in sorted(zip(wn[keep].tolist(), (-s.real[keep] / wn[keep]).tolist())):
        if abs(z) <= 1e-12:
            z = 0.0  # an undamped pair whose eigenvalues came out with +-1e-17 of damping
        if not 0.0 <= z <= zeta_max:
            continue
        if out and abs(w - out[-1][0]) <= rtol * w and abs(z - out[-1][1]) <= rtol * max(z, 1e-3):
            continue
        out.append((float(w), float(z)))
    return out


def for_system(sys, kind: str = "zvd", *, zeta_max: float = 0.3, **design):
    """A shaper for every lightly damped pole pair of ``sys``; several modes are convolved.

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace, scipy.signal.lti or dlti, or a flexctl plant
        See :func:`modes`.
    kind : str
        The design per mode: one of ``"zv"``, ``"zvd"``, ``"zvdd"``, ``"zvddd"``, ``"mzv"``, ``"ei"``, ``"ei2"``,
        ``"ei3"`` (the functions of :mod:`flexctl.shaping`).
    zeta_max : float
        The damping below which a pole pair is "lightly damped" (see :func:`modes`).
    **design
        Passed to each design, e.g. ``vtol`` for the EI shapers.

    Returns
    -------
    flexctl.shaping.Shaper
        The convolution of one ``kind`` shaper per mode, lowest frequency first; named ``"zvd"`` for one mode,
        ``"zvd*zvd"`` for two, ...

    Raises
    ------
    ValueError
        ``kind`` unknown, ``zeta_max`` out of range, or no lightly damped pole pair (naming ``sys``).
    """
    if not isinstance(kind, str) or kind not in KINDS:
        raise ValueError(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    found = modes(sys, zeta_max)
    if not found:
        raise ValueError(f"sys: no lightly damped pole pair (zeta <= {zeta_max:g}); nothing to shape")
    design_fn = getattr(_shapers, kind)
    return _shapers.convolve(*(design_fn(wn, zeta, **design) for wn, zeta in found))


def state_space(a, b, c, d=None, *, states=None, inputs=None, outputs=None, name=None, what="linear()"):
    """``control.StateSpace(a, b, c, d)`` (continuous), with signal names when given.

    Parameters
    ----------
    a, b, c : array_like
        State, input and output matrices (each made at least 2-D, float64).
    d : array_like, optional
        Feedthrough matrix; zeros of shape ``(c.shape[0], b.shape[1])`` by default.
    states, inputs, outputs : sequence of str, optional
        Signal names, passed to ``control.ss`` when given.
    name : str, optional
        The system's name.
    what : str, optional
        What needs python-control, for the ImportError's message.

    Returns
    -------
    control.StateSpace
        The continuous system.

    Raises
    ------
    ImportError
        python-control is not installed; the message names the extra ``flexctl[control]``.
    """
    control = require_control(what)
    a, b, c = (np.atleast_2d(np.asarray(m, dtype=np.float64)) for m in (a, b, c))
    d = np.zeros((c.shape[0], b.shape[1])) if d is None else np.atleast_2d(np.asarray(d, dtype=np.float64))
    names = {k: list(val) for k, val in (("states", states), ("inputs", inputs), ("outputs", outputs))
             if val is not None}
    if name is not None:
        names["name"] = name
    return control.ss(a, b, c, d, **names)


def discrete(sys, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Ad, Bd)`` of a python-control or scipy system at sample period ``dt``.

    A discrete system must have that sample period (ValueError naming ``dt`` otherwise; a python-control
    ``dt=True``, unspecified, is taken to be ``dt``). A continuous one is discretised by the library itself,
    ``control.c2d(sys, dt, "zoh")`` or scipy's ``lti.to_discrete(dt, "zoh")``: exact for an input held over each step.
    Transfer functions are realised by the library's own conversion (``control.ss`` / ``to_ss()``).

    Parameters
    ----------
    sys : control.LTI or scipy.signal.lti / dlti
        The system, continuous or discrete.
    dt : float
        Sample period, s, > 0.

    Returns
    -------
    Ad : ndarray, shape (nx, nx)
        Discrete state matrix, float64.
    Bd : ndarray, shape (nx, nu)
        Discrete input matrix, float64.

    Raises
    ------
    TypeError
        ``sys`` is neither a python-control nor a scipy LTI system.
    ValueError
        ``dt`` not > 0, not the discrete system's sample time, or giving a non-finite discretisation; the
        message starts with ``dt``.
    """
    dt = v.positive(dt, "dt")
    if _is_control(sys):
        control = require_control("a python-control plant")
        if sys.isdtime():
            if sys.dt is not True and not math.isclose(float(sys.dt), dt, rel_tol=1e-12, abs_tol=0.0):
                raise ValueError(f"dt: the system's sample time is {sys.dt!r}, not {dt!r}")
            sd = control.ss(sys)
        else:
            sd = control.c2d(control.ss(sys), dt, method="zoh")
        ad, bd = sd.A, sd.B
    elif _is_scipy(sys):
        if getattr(sys, "dt", None) is not None:
            if not math.isclose(float(sys.dt), dt, rel_tol=1e-12, abs_tol=0.0):
                raise ValueError(f"dt: the system's sample time is {sys.dt!r}, not {dt!r}")
            sd = sys.to_ss()
        else:
            sd = sys.to_discrete(dt, method="zoh").to_ss()
        ad, bd = sd.A, sd.B
    else:
        raise TypeError(f"plant: expected an object with discretize(dt), a python-control or a scipy LTI system, "
                        f"got {type(sys).__name__}")
    ad, bd = np.array(ad, dtype=np.float64), np.array(bd, dtype=np.float64)
    if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))):
        raise ValueError(f"dt: the discretisation is not finite at dt = {dt!r}")
    return ad, bd


def discrete_matrices(sys, name: str = "A") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of a discrete python-control or scipy system (its own state-space realisation).

    Parameters
    ----------
    sys : control.LTI or scipy.signal.dlti
        A discrete system.
    name : str, optional
        The parameter's name, to start the error messages.

    Returns
    -------
    A, B, C, D : ndarray
        The state-space matrices, float64.

    Raises
    ------
    TypeError
        ``sys`` is neither a python-control nor a scipy LTI system; the message starts with ``name``.
    ValueError
        ``sys`` is continuous (discretise it first: ``control.c2d(sys, dt)``) or a python-control system with
        an unspecified sample time (``dt=True``); the message starts with ``name``.
    """
    if not is_system(sys):
        raise TypeError(f"{name}: expected a python-control or scipy LTI system, got {type(sys).__name__}")
    if _sample_time(sys, name) is None:
        raise ValueError(f"{name}: a continuous system; discretise it first (control.c2d(sys, dt, 'zoh'))")
    if _is_control(sys):
        sd = require_control("a python-control plant").ss(sys)
    else:
        sd = sys.to_ss()
    return tuple(np.array(m, dtype=np.float64) for m in (sd.A, sd.B, sd.C, sd.D))
