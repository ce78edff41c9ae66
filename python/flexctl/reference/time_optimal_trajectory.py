"""Time-optimal rest-to-rest trajectories of the rigidised plant (Jalili & Olgac 1998, sec. 2.1, eq. 23-25), with an
optional jerk limit: the pure-Python twin of :class:`flexctl._core.TimeOptimalTrajectory`, with its signature and
its sampling by step (``t_k = k dt``); :func:`at` evaluates the same profile at any times in seconds.

Bang-bang profile (eq. 23-25)
-----------------------------
The flexible plant is rigidised and its inertia scaled by ``gamma`` (eq. 24): ``theta'' = u / (gamma I)``,
``|u| <= u_max``. Moving ``D`` from rest to rest in minimum time is bang-bang (Pontryagin, eq. 3): full
acceleration ``a = u_max / (gamma I)`` up to the switch at ``t_s / 2``, full deceleration after. Each half covers
``D / 2 = a (t_s / 2)^2 / 2``, so (eq. 25)::

    t_s = 2 sqrt(gamma I |D| / u_max)
    x(t) = a t^2 / 2                        0 <= t < t_s / 2
           D - a (t_s - t)^2 / 2            t_s / 2 <= t < t_s
           D                                t >= t_s

(``sign(D)`` times this for a backward move). ``gamma = 1`` is the true time-optimal profile, ``gamma > 1`` slower
and gentler, ``gamma = 0`` the raw step (duration 0, ``x = D`` for ``t >= 0``).

Jerk-limited profile (the smoothing Jalili & Olgac suggest, sec. 4.2.4)
------------------------------------------------------------------------
The bang-bang acceleration jumps by ``2a`` at ``t_s / 2``. With ``|x'''| <= J`` as well as ``|x''| <= a`` (and no
velocity limit) the time-optimal rest-to-rest profile is the symmetric "double S" with no cruise phase: jerk
``+J`` for ``Tj``, 0 for ``Ta``, ``-J`` for ``2 Tj`` (through the velocity peak at the midpoint), 0 for ``Ta``,
``+J`` for ``Tj``. The acceleration phase ends at rest acceleration with ``v_peak = a_p (Tj + Ta)`` and, being
point-symmetric about its own midpoint in velocity, covers ``v_peak (2 Tj + Ta) / 2``; the deceleration mirrors
it, so::

    |D| = a_p (Tj + Ta) (2 Tj + Ta),      duration = 4 Tj + 2 Ta

* ``|D| >= 2 a^3 / J^2`` (enough room to reach ``a``): ``a_p = a``, ``Tj = a / J`` and ``Ta`` is the positive root
  of ``Ta^2 + 3 Tj Ta + 2 Tj^2 - |D| / a = 0``, evaluated without cancellation as
  ``Ta = 2 (|D|/a - 2 Tj^2) / (3 Tj + sqrt(Tj^2 + 4 |D| / a))``. (The test is made as ``|D|/a >= 2 Tj^2``.)
* otherwise the acceleration limit is never reached: ``Ta = 0``, ``a_p = J Tj < a`` and ``|D| = 2 J Tj^3``, so
  ``Tj = cbrt(|D| / (2 J))``.

As ``J -> inf``, ``Tj -> 0`` and ``Ta -> sqrt(|D| / a) = t_s / 2``: the bang-bang profile is the limit. With
``gamma = 0`` and a jerk limit there is no acceleration limit (``a = inf``): the profile is the pure-jerk one of
the second case, not the raw step, so that the jerk bound still holds.

Sampling conventions (shared with :class:`flexctl._core.TimeOptimalTrajectory`)
-------------------------------------------------------------------------------
Derivatives 0..4 (position, velocity, acceleration, jerk, snap). The profile is right-continuous: at a phase
boundary the phase that starts there is used (the acceleration is ``+a`` at ``t = 0`` and ``-a`` at ``t_s / 2``,
0 at ``t = duration``). Impulses are not representable: the bang-bang jerk and every snap are reported as 0 (their
Dirac impulses at the switching instants are omitted), the jerk-limited jerk is piecewise constant. ``t < 0``
gives the rest state 0, ``t >= duration`` gives ``(D, 0, 0, 0, 0)``. The second half is evaluated in the time to
go ``r = duration - t`` through the symmetry ``x(duration - r) = D - x(r)``, which is eq. 23's form and keeps the
final approach exact. The C++ core uses the same phase times and the same expressions in the same order, so the
two agree to rounding (numpy's ``cbrt`` and the C library's may differ in the last bit).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate as _v
from .._contract import reject

__all__ = ["TimeOptimalTrajectory", "at"]

_MIN_NORMAL = float(np.finfo(np.float64).tiny)

#: Config field names, in the order the checks are made (the first failure is reported).
FIELDS = ("distance", "inertia", "u_max", "gamma", "jerk_max", "dt")

_RULES = {
    "distance": "finite; the move must be representable at this scale (the plan reaches |D|/2 at the midpoint)",
    "inertia": "finite, > 0",
    "u_max": "finite, > 0; with gamma > 0, u_max / (gamma * inertia) must be a normal finite number",
    "gamma": "finite, >= 0",
    "jerk_max": "None, or finite and > 0",
    "dt": "finite, > 0",
}


def _field(value, name: str) -> float:
    """A real scalar (TypeError naming ``name`` otherwise); NaN/Inf rejected naming it."""
    x = _v.real_number(value, name)
    if not math.isfinite(x):
        raise reject(name, "NotFinite", _RULES[name], f"got {x}")
    return x


def _positive(value, name: str) -> float:
    x = _field(value, name)
    if not x > 0.0:
        raise reject(name, "OutOfRange", _RULES[name], f"got {x}")
    return x


class TimeOptimalTrajectory:
    """Time-optimal rest-to-rest profile of ``theta'' = u / (gamma I)``, ``|u| <= u_max``, optionally jerk-limited.

    Parameters
    ----------
    distance : float
        ``D``, finite; negative moves backwards, 0 gives the rest state.
    inertia : float
        Rigid-body inertia ``I`` (the mass for a translating plant), finite and > 0.
    u_max : float
        Actuator bound ``M``, finite and > 0.
    gamma : float, default 1
        Inertia scaling of eq. 24, finite and >= 0 (0: the raw step, or the pure-jerk profile with ``jerk_max``).
    dt : float, default 1e-3
        Sample period, s (finite, > 0): :meth:`step`, :meth:`run` and :meth:`sample` give the profile at
        ``t_k = k dt`` (``k`` an integer counter, as the core does; :func:`at` takes times in seconds).
    jerk_max : float or None
        Jerk bound ``J`` > 0, or None for the bang-bang profile.

    Raises
    ------
    ValueError
        A parameter out of range; the message starts with its name and ``':'`` (a
        :class:`flexctl._contract.ConfigError`). Checks in the order distance, inertia, u_max, gamma,
        jerk_max, dt, then two joint ones: with ``gamma > 0``, ``a = u_max / (gamma * inertia)`` must be a normal
        finite number (else ``u_max``); and the plan must be finite and reproduce the move, the position at the
        end of the acceleration half within ``1e-9`` relative of ``|D|/2`` (else ``distance``: the move is not
        representable at this scale, e.g. when ``|D|/a`` underflows). ``D = 0`` is always valid.
    TypeError
        A parameter that is not a real number.
    """

    def __init__(self, distance, inertia, u_max, gamma=1.0, dt=1e-3, jerk_max=None):
        self.distance = _field(distance, "distance")
        self.inertia = _positive(inertia, "inertia")
        self.u_max = _positive(u_max, "u_max")
        self.gamma = _field(gamma, "gamma")
        if self.gamma < 0.0:
            raise reject("gamma", "OutOfRange", _RULES["gamma"], f"got {self.gamma}")
        self.jerk_max = None if jerk_max is None else _positive(jerk_max, "jerk_max")
        self.dt = _positive(dt, "dt")
        self._plan()
        self._k = 0

    # -- phase times, computed once (same expressions as the C++ configure()) --------------------------------
    def _plan(self) -> None:
        dist = abs(self.distance)
        self._sign = -1.0 if self.distance < 0.0 else 1.0
        self._dist = dist
        gi = self.gamma * self.inertia
        # gamma = 0: no inertia, no acceleration limit. gamma * I underflowing to 0 is rejected just below.
        a = math.inf if gi == 0.0 else self.u_max / gi
        if self.gamma > 0.0 and not (_MIN_NORMAL <= a < math.inf):  # overflow: NotFinite, underflow: OutOfRange
            raise reject("u_max", "NotFinite" if a == math.inf else "OutOfRange", _RULES["u_max"],
                         f"u_max / (gamma * inertia) = {a!r}")
        if self.jerk_max is None:
            j = 0.0
            if self.gamma == 0.0:
                ap, tj, ta, h = math.inf, 0.0, 0.0, 0.0  # raw step
            else:
                h = math.sqrt(gi * dist / self.u_max)  # t_s / 2, eq. 25
                ap, tj, ta = a, 0.0, h
        else:
            j = self.jerk_max
            tj_full = a / j if a < math.inf else math.inf
            d_over_a = dist / a if a < math.inf else 0.0
            if a < math.inf and d_over_a >= 2.0 * tj_full * tj_full:
                tj = tj_full
                root = math.sqrt(tj * tj + 4.0 * d_over_a)
                if not math.isfinite(root):
                    raise reject("distance", "NotFinite", _RULES["distance"],
                                 "the move is not representable at this scale")
                den = 3.0 * tj + root
                # IEEE semantics (as the C++): 0/0 from an underflowed tj is NaN, rejected below
                ta = 2.0 * (d_over_a - 2.0 * tj * tj) / den if den != 0.0 else math.nan
                ap = a
            else:
                tj = float(np.cbrt(dist / (2.0 * j)))
                ta = 0.0
                ap = j * tj
            h = tj + ta + tj
        t1 = tj
        t2 = tj + ta  # bang-bang: 0 + h == h exactly, so phases A, C and their mirrors are empty
        self._j, self._ap = j, ap
        self._t1, self._t2, self._h, self._T = t1, t2, h, 2.0 * h
        self._b4, self._b5 = self._T - t2, self._T - t1
        if ap < math.inf:
            # states at the starts of phases B and C (phase A, jerk +J from rest, is in closed form)
            self._v1 = 0.5 * j * tj * tj
            self._p1 = j * tj * tj * tj / 6.0
            self._v2 = self._v1 + ap * ta
            self._p2 = self._p1 + self._v1 * ta + 0.5 * ap * ta * ta
        else:
            self._v1 = self._p1 = self._v2 = self._p2 = 0.0
        plan = (j, t1, t2, h, self._T, self._b4, self._b5, self._v1, self._p1, self._v2, self._p2)
        if not all(math.isfinite(q) for q in plan):
            raise reject("distance", "NotFinite", _RULES["distance"], "the move is not representable at this scale")
        if ap < math.inf and self._T > 0.0:  # (the raw step, or a move shorter than rounding, has no half to check)
            # the acceleration half must end at |D|/2: the position at h from phase C's expression
            tau = h - t2
            x_mid = self._p2 + self._v2 * tau + 0.5 * ap * tau * tau - j * tau * tau * tau / 6.0
            half = 0.5 * dist
            if not abs(x_mid - half) <= 1e-9 * half:
                raise reject("distance", "OutOfRange", _RULES["distance"],
                             f"the move is not representable at this scale (x(h) = {x_mid!r}, |D|/2 = {half!r})")

    # -- read-only -----------------------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """Time to reach ``D`` and rest, s (``t_s`` of eq. 25 for the bang-bang profile)."""
        return self._T

    @property
    def peak_acceleration(self) -> float:
        """Largest ``|x''|``: ``u_max / (gamma I)`` (bang-bang; inf for the raw step), ``J Tj`` when reduced."""
        return self._ap

    @property
    def jerk_time(self) -> float:
        """``Tj``: length of each jerk ramp (0 for the bang-bang profile)."""
        return self._t1

    @property
    def constant_acceleration_time(self) -> float:
        """``Ta``: length of each constant-acceleration phase (``t_s / 2`` for the bang-bang profile)."""
        return self._t2 - self._t1

    # -- sampling --------------------------------------------------------------------------------------------
    def _first_half(self, tau: np.ndarray, phase: int) -> tuple[np.ndarray, ...]:
        """(pos, vel, acc, jerk) of the acceleration half, phase 0 = A, 1 = B, 2 = C, tau from phase start."""
        j, ap = self._j, self._ap
        one = np.ones_like(tau)
        if phase == 0:  # jerk +J from rest
            return j * tau * tau * tau / 6.0, 0.5 * j * tau * tau, j * tau, j * one
        if phase == 1:  # constant acceleration a_p
            return self._p1 + self._v1 * tau + 0.5 * ap * tau * tau, self._v1 + ap * tau, ap * one, 0.0 * one
        # jerk -J towards the velocity peak
        pos = self._p2 + self._v2 * tau + 0.5 * ap * tau * tau - j * tau * tau * tau / 6.0
        vel = self._v2 + ap * tau - 0.5 * j * tau * tau
        return pos, vel, ap - j * tau, -j * one

    def _at(self, tt: np.ndarray) -> np.ndarray:
        """Derivatives 0..4 at the times ``tt`` (s, 1-D float64, no NaN), shape ``(len(tt), 5)``."""
        out = np.zeros((tt.size, 5))
        out[tt >= self._T, 0] = self._dist
        if self._T > 0.0:
            t1, t2, h, T, b4, b5 = self._t1, self._t2, self._h, self._T, self._b4, self._b5
            # Acceleration half, in t; deceleration half, in the time to go r = T - t (mirror image).
            for lo, hi, phase, start, mirrored in (
                (0.0, t1, 0, 0.0, False),
                (t1, t2, 1, t1, False),
                (t2, h, 2, t2, False),
                (h, b4, 2, t2, True),
                (b4, b5, 1, t1, True),
                (b5, T, 0, 0.0, True),
            ):
                m = (tt >= lo) & (tt < hi)
                if not np.any(m):
                    continue
                tau = ((T - tt[m]) if mirrored else tt[m]) - start
                pos, vel, acc, jerk = self._first_half(tau, phase)
                if mirrored:
                    pos, acc = self._dist - pos, -acc  # x(T - r) = D - x(r), x''(T - r) = -x''(r)
                out[m, 0], out[m, 1], out[m, 2], out[m, 3] = pos, vel, acc, jerk
        out *= self._sign
        return out

    # -- the core's interface: t_k = k dt from an integer counter ---------------------------------------------
    def sample(self, k) -> np.ndarray:
        """Derivatives 0..4 at ``t = k dt`` for an integer or a 1-D integer array ``k >= 0``, shape ``(n, 5)``
        (one row for a scalar ``k``); :attr:`index` unchanged.

        Raises
        ------
        TypeError
            ``k`` not made of integers (the message starts with ``k``).
        ValueError
            ``k`` negative or not a scalar or a 1-D array (the message starts with ``k``).
        """
        kk = np.asarray(k)
        if kk.size and not np.issubdtype(kk.dtype, np.integer):
            raise TypeError(f"k: expected integers, got {kk.dtype}")
        if kk.ndim > 1:
            raise ValueError(f"k: expected a scalar or a 1-D array, got shape {kk.shape}")
        kk = kk.reshape(-1).astype(np.int64)
        if np.any(kk < 0):
            raise ValueError(f"k: must be >= 0, got {int(kk.min())}")
        return self._at(kk.astype(np.float64) * self.dt)

    def step(self) -> np.ndarray:
        """Derivatives 0..4 at ``t = index * dt``, shape (5,); then ``index += 1``."""
        row = self._at(np.array([float(self._k) * self.dt]))[0]
        self._k += 1
        return row

    def run(self, n) -> np.ndarray:
        """``n`` consecutive :meth:`step` s, shape (n, 5); the counter continues."""
        n = _v.integer(n, "n", 0)
        out = self._at(np.arange(self._k, self._k + n, dtype=np.int64).astype(np.float64) * self.dt)
        self._k += n
        return out

    def reset(self) -> None:
        """Rewind to ``k = 0``."""
        self._k = 0

    @property
    def index(self) -> int:
        """Index ``k`` of the next :meth:`step`."""
        return self._k

    @property
    def config(self) -> dict:
        """The configuration in force, by the core's field names."""
        return {"distance": self.distance, "inertia": self.inertia, "u_max": self.u_max, "gamma": self.gamma,
                "dt": self.dt, "jerk_max": self.jerk_max}

    def __repr__(self) -> str:
        jm = "" if self.jerk_max is None else f", jerk_max={self.jerk_max!r}"
        return (
            f"TimeOptimalTrajectory(distance={self.distance!r}, inertia={self.inertia!r}, u_max={self.u_max!r}, "
            f"gamma={self.gamma!r}, dt={self.dt!r}{jm}) # duration {self._T:.6g} s"
        )


def at(trajectory: TimeOptimalTrajectory, t, order: int = 4) -> np.ndarray:
    """The profile of ``trajectory`` at the times ``t`` (s, scalar or 1-D), in continuous time.

    Returns an array of shape ``(len(t), order + 1)`` (one row for a scalar ``t``): position, velocity,
    acceleration, jerk, snap. Impulses are omitted (jerk of the bang-bang profile and every snap are 0).
    ``t < 0`` gives 0, ``t >= duration`` gives ``(D, 0, ...)``. :meth:`TimeOptimalTrajectory.sample` is this at
    ``t = k dt``; the closed forms (eq. 23-25) and the continuity at the switching instants are checked on it.

    Raises
    ------
    TypeError
        ``order`` not an integer or ``t`` not real numbers (naming it).
    ValueError
        ``order`` outside 0..4, ``t`` NaN or not a scalar or a 1-D array (naming it).
    """
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        raise TypeError(f"order: expected an integer, got {type(order).__name__}")
    if not 0 <= order <= 4:
        raise ValueError(f"order: must lie in 0..4, got {order}")
    try:
        tt = np.array(t, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError("t: expected real numbers") from exc
    if tt.ndim == 0:
        tt = tt.reshape(1)
    if tt.ndim != 1:
        raise ValueError(f"t: expected a scalar or a 1-D array, got shape {tt.shape}")
    if np.any(np.isnan(tt)):
        raise ValueError("t: must not be NaN")
    return trajectory._at(tt)[:, : order + 1]
