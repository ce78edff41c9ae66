"""STM scan profiles on the PZT scanner, and the Fig. 8 closed loop (Xu & Meckl, the STM scanner paper).

Scan cycle (sec. "Robust command shaping for velocity tracking")
----------------------------------------------------------------
From rest at ``y = 0``: an acceleration section of ``N1`` samples, then ``Ns = D / (v_d dt)`` scan samples on
which the input is the ramp ``u(N1 + j) = u_T + w0 dt j`` (``w0 = v_d / G(0)``, eq. 11), then a return section of
``N2`` samples back to rest at ``y = 0``; the input is 0 afterwards. Cycle time ``(N1 + Ns + N2) dt``.

* Velocity tracking: at ``T = N1 dt`` the (augmented) state must equal its own steady state under the ramp
  (:meth:`flexctl.robust_shaping.RobustModel.ramp_state`, the discrete form of eq. 16-17); then the nominal plant
  tracks ``v_d`` exactly during the scan and ``y(T) = G(0) u_T - beta w0`` (eq. 18): choosing ``y(T)`` is
  choosing ``u_T``. The velocity tolerance (0.1 um/s) is the acceptance test of the nominal profile (every scan
  sample's finite-difference velocity within it), asserted in the tests.
* Eq. 18 search, solved exactly: for each section length ``N`` the feasible set of ``u_T`` is an interval (the
  projection of a polytope), found by two linprog (HiGHS) solves (min and max ``u_T``), nested in ``N``. The
  fastest cycle is the smallest ``N1 + N2`` whose two intervals intersect (the scan offset solved jointly as a
  variable). :func:`eq18_grid_search` is the paper's iteration over a grid of ``y(T)`` values and finds the same
  minimum (tested).
* ``y(T) >= 0`` by default (``y_t_min = 0``; Fig. 7's axis): without it the 1st-order design reaches its speed at
  ``y(T) = -6 um`` after a long excursion below the start, and its perturbed ``e_t`` grows eightfold.
* Tie-break (deterministic): among the splits ``(N1, N2)`` reaching the minimum, the one whose intersection is
  widest (then the smaller ``N1``); ``u_T`` at the intersection's midpoint, so neither section sits on its
  feasibility boundary. Each section's input is then the least-energy input meeting its constraints (the LP
  vertex is not unique). Across the whole tie interval ``e_t`` and ``e_r`` change by less than 3 %.
* Orders: ``order_track`` robustifies the acceleration section (its transient at ``T`` is the tracking error),
  ``order_return`` the return. Non-robust 0/0, 1st-order 1/1, 2nd-order 2/2, combined-robust 1/2 (Fig. 6).
* Perturbation: both mode frequencies scaled by ``lam`` (zero pair, dampings and ``K`` fixed, so the DC gain
  scales by ``lam^-4``). ``e_t`` = the largest ``|y(k) - y_ss(k)|`` over the scan samples ``k = N1 .. N1 + Ns``,
  where ``y_ss`` is the perturbed plant's own steady-state response to the same ramp input (the transient, not the
  ramp's phase lag or gain); ``e_r`` = the largest ``|y(k)|`` after the return (``k >= N1 + Ns + N2``, 400
  samples); both the worst over ``lam`` on 21 points in [0.9, 1.1].
* Values not legible in the paper: scan length ``D = 5 um`` and ``|u| <= 50 V`` (the drive range of the PZT model). Checked
  alternatives: ``D = 10 um`` or ``|u| <= 20 V`` make the scan infeasible (the ramp alone needs 53 V or 27 V of
  input); ``D = 2 um`` gives cycles 4.0 / 7.4 / 11.2 / 9.4 ms and ``|u| <= 100 V`` 7.0 / 10.2 / 14.0 / 12.2 ms,
  against 7.2 / 10.6 / 14.6 / 12.6 ms here and the paper's 8.4 / 10.4 / 14.8 / 13.4 ms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _core, reference
from .. import hysteresis as hy
from .. import robust_shaping as rs
from .plants.pzt import DT, PZT

#: Scan speed (um/s), scan length (um), velocity tolerance (um/s), actuator limit (V), frequency perturbation.
V_D, D, V_TOL, U_MAX, PERTURBATION = 1e3, 5.0, 0.1, 50.0, 0.10
#: Perturbation grid for the worst-case errors.
LAMBDAS = np.linspace(1.0 - PERTURBATION, 1.0 + PERTURBATION, 21)
TAIL = 400

PROFILES = {"non-robust": (0, 0), "1st-order": (1, 1), "2nd-order": (2, 2), "combined": (1, 2)}
_SECTIONS: dict = {}


def linear_pzt(scale: float = 1.0) -> PZT:
    """Table I's linear part with both mode frequencies scaled by ``scale`` (no hysteresis needed).

    Parameters
    ----------
    scale : float, optional
        Factor on ``f_1 = 242 Hz`` and ``f_2 = 777 Hz`` (the perturbation ``lam``), > 0; zeros, dampings and ``K``
        are kept.

    Returns
    -------
    PZT
        The plant, with an identity hysteresis (input V, output um).

    Raises
    ------
    ValueError
        ``scale`` <= 0 or non-finite; the message names ``f_1`` (the first scaled frequency).
    """
    return PZT(f_1=242.0 * scale, f_2=777.0 * scale, hysteresis=_NoHysteresis())


class _NoHysteresis:
    def reset(self):
        pass

    def run(self, u):
        return np.asarray(u, dtype=np.float64)


_DEFAULT_PLANT = linear_pzt()


class _Section:
    """Feasible ``u_T`` intervals of one section for each length ``N`` (cached)."""

    def __init__(self, model: rs.RobustModel, kind: str, slope: float, ns: int, u_max: float):
        self.m, self.kind, self.s, self.ns, self.u_max = model, kind, slope, ns, u_max
        self.cache: dict[int, tuple[float, float] | None] = {}
        self.ut_bounds = (-u_max, u_max - slope * (ns - 1))

    def constraints(self, n: int):
        m, s = self.m, self.s
        phi = m.lifted(n)
        e = m.equilibrium(1.0)
        re = m.ramp_state(0.0, 1.0)  # = -R e
        if self.kind == "accel":  # Phi U - e u_T = -R e s   (from rest)
            aeq = np.column_stack([phi, -e])
            beq = re * s
        else:  # Ad^n (e (u_T + s Ns) - R e s) + Phi U = 0
            an = m.power(n)
            aeq = np.column_stack([phi, an @ e])
            beq = -an @ (e * s * self.ns + re * s)
        bounds = [(-self.u_max, self.u_max)] * n + [self.ut_bounds]
        return aeq, beq, bounds

    def interval(self, n: int):
        if n not in self.cache:
            aeq, beq, bounds = self.constraints(n)
            c = np.zeros(n + 1)
            c[-1] = 1.0
            lo = rs.lp(aeq, beq, bounds, c=c)
            if lo.status != 0:
                self.cache[n] = None
            else:
                hi = rs.lp(aeq, beq, bounds, c=-c)
                self.cache[n] = (float(lo.x[-1]), float(hi.x[-1])) if hi.status == 0 else None
        return self.cache[n]

    def first_feasible(self, n_max: int) -> int:
        """Smallest N with a non-empty interval (feasibility is monotone in N: bisection)."""
        lo, hi = 0, 1
        while self.interval(hi) is None:
            lo, hi = hi, 2 * hi
            if hi > n_max:
                raise ValueError(f"n_max: no feasible {self.kind} section within {n_max} steps")
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (lo, mid) if self.interval(mid) is not None else (mid, hi)
        return hi

    def design(self, n: int, u_t: float) -> rs.Design:
        m, s = self.m, self.s
        if self.kind == "accel":
            z0, zf = np.zeros(m.nz), m.ramp_state(u_t, s)
        else:
            z0, zf = m.ramp_state(u_t, s, self.ns), np.zeros(m.nz)
        return rs.energy_optimal_states(m, z0, zf, self.u_max, n)


@dataclass(frozen=True)
class ScanProfile:
    """A designed scan cycle: ``u`` (N1 + Ns + N2,), section lengths, ``u_T``, ``y_T`` (eq. 18), the orders."""

    u: np.ndarray
    n1: int
    ns: int
    n2: int
    u_t: float
    y_t: float
    order_track: int
    order_return: int
    dt: float
    slope: float
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.n1 + self.ns + self.n2

    @property
    def cycle_ms(self) -> float:
        return 1e3 * self.n * self.dt


def _setup(order_track, order_return, plant, dt, v_d, d, u_max, method, y_t_min=None):
    plant = _DEFAULT_PLANT if plant is None else plant
    ns = int(round(d / (v_d * dt)))
    if ns < 1 or not math.isclose(ns * v_d * dt, d, rel_tol=1e-9):
        raise ValueError(f"d: the scan length must be a whole number of samples of v_d dt, got {d!r}")
    slope = v_d / plant.dc_gain * dt  # input increment per sample, eq. 11
    key = (dt, v_d, d, u_max, method, y_t_min)
    acc = _section(plant, key, order_track, "accel", slope, ns)
    ret = _section(plant, key, order_return, "return", slope, ns)
    return plant, ns, slope, acc, ret


def _section(plant, key, order, kind, slope, ns):
    """A section, shared between profiles on the default plant (its interval cache is pure)."""
    dt, _, _, u_max, method, y_t_min = key
    if plant is _DEFAULT_PLANT and (order, kind) + key in _SECTIONS:
        return _SECTIONS[(order, kind) + key]
    sec = _Section(rs.RobustModel(plant, dt, order, method), kind, slope, ns, u_max)
    if y_t_min is not None:  # y(T) >= y_t_min  <=>  u_T >= its eq. 18 preimage (G(0) > 0)
        y0 = _y_of_ut(sec.m, 0.0, slope)
        g0 = _y_of_ut(sec.m, 1.0, slope) - y0
        sec.ut_bounds = (max(sec.ut_bounds[0], (y_t_min - y0) / g0), sec.ut_bounds[1])
    if plant is _DEFAULT_PLANT:
        _SECTIONS[(order, kind) + key] = sec
    return sec


def _y_of_ut(plant_model: rs.RobustModel, u_t: float, slope: float) -> float:
    return float(plant_model.C[0] @ plant_model.physical_ramp_state(u_t, slope))


def scan_profile(order_track: int = 1, order_return: int | None = None, plant=None, dt: float = DT,
                 v_d: float = V_D, d: float = D, u_max: float = U_MAX, method: str = "augment",
                 n_max: int = 200, return_steps: int | None = None, y_t_min: float | None = 0.0) -> ScanProfile:
    """The fastest velocity-tracking scan cycle (module docstring), or with ``return_steps`` = ``k_r`` the
    time-energy-optimal return of that length (eq. 19; the acceleration and ``u_T`` of the time-optimal
    profile are kept, as in Fig. 7).

    Parameters
    ----------
    order_track : int, optional
        Robustness order (0-3, eq. 14-17) of the acceleration section.
    order_return : int, optional
        Robustness order (0-3) of the return section; default ``order_track``.
    plant : PZT, optional
        Linear plant (continuous ``a``, ``b``, ``c`` and ``dc_gain``); default Table I's (:func:`linear_pzt`).
    dt : float, optional
        Sample period, s.
    v_d : float, optional
        Scan speed, um/s.
    d : float, optional
        Scan length, um; must be a whole number ``Ns`` of samples ``v_d dt``.
    u_max : float, optional
        Actuator limit ``|u| <= u_max`` (eq. 5), V.
    method : "augment" | "derivative", optional
        Robustification form (:mod:`flexctl.robust_shaping`).
    n_max : int, optional
        Largest section length ``N1`` or ``N2`` searched, samples.
    return_steps : int, optional
        ``k_r``: the return section's length ``N2`` for the time-energy optimum; default the time-optimal ``N2``.
    y_t_min : float or None, optional
        Lower bound on ``y(T)`` (eq. 18), um; None for no bound.

    Returns
    -------
    ScanProfile
        The input ``u`` (``N1 + Ns + N2``,), V, the section lengths, ``u_T``, ``y_T`` and the orders;
        ``extra`` holds the feasible ``u_T`` ``interval`` and ``method``.

    Raises
    ------
    ValueError
        ``d`` not a whole number of samples; ``n_max`` when no section or cycle is feasible within it;
        ``n_steps`` when the return cannot be made in ``return_steps``; ``order`` / ``method`` / ``dt`` out of
        range. The message starts with the name.
    """
    order_return = order_track if order_return is None else order_return
    plant, ns, slope, acc, ret = _setup(order_track, order_return, plant, dt, v_d, d, u_max, method, y_t_min)
    a0, r0 = acc.first_feasible(n_max), ret.first_feasible(n_max)
    best = None
    for total in range(a0 + r0, 2 * n_max + 1):
        cands = []
        for n1 in range(a0, total - r0 + 1):
            i1, i2 = acc.interval(n1), ret.interval(total - n1)
            if i1 is None or i2 is None:
                continue
            lo, hi = max(i1[0], i2[0]), min(i1[1], i2[1])
            if lo <= hi:
                cands.append((-(hi - lo), n1, lo, hi))
        if cands:
            best = (total,) + min(cands)
            break
    if best is None:
        raise ValueError(f"n_max: no scan cycle within {n_max} steps per section")
    _, _, n1, lo, hi = best
    n2 = best[0] - n1
    u_t = 0.5 * (lo + hi)
    ua = acc.design(n1, u_t).u
    if return_steps is not None:
        n2 = int(return_steps)
    ur = ret.design(n2, u_t).u
    us = u_t + slope * np.arange(ns)
    u = np.concatenate([ua, us, ur])
    y_t = _y_of_ut(acc.m, u_t, slope)
    return ScanProfile(u, n1, ns, n2, u_t, y_t, order_track, order_return, dt, slope,
                       {"interval": (lo, hi), "method": method})


def eq18_grid_search(order_track: int, order_return: int, y_grid, plant=None, dt: float = DT, v_d: float = V_D,
                     d: float = D, u_max: float = U_MAX, n_max: int = 200) -> list[tuple[float, int, int]]:
    """The paper's eq. 18 iteration: for each ``y(T)`` in ``y_grid`` the time-optimal section lengths
    ``(y_T, N1, N2)`` found by linprog feasibility at that fixed ``u_T`` (``N1 + Ns + N2`` the maneuver time).

    Parameters
    ----------
    order_track, order_return : int
        Robustness orders (0-3, eq. 14-17) of the acceleration and return sections.
    y_grid : array_like
        Scan start positions ``y(T)`` to try, um; each fixes ``u_T`` by eq. 18.
    plant : PZT, optional
        Linear plant; default Table I's (:func:`linear_pzt`).
    dt : float, optional
        Sample period, s.
    v_d : float, optional
        Scan speed, um/s.
    d : float, optional
        Scan length, um; a whole number of samples ``v_d dt``.
    u_max : float, optional
        Actuator limit, V.
    n_max : int, optional
        Largest section length tried, samples.

    Returns
    -------
    list of (float, int, int)
        ``(y_T, N1, N2)`` per grid value, in order; ``N1`` or ``N2`` is None when no length up to ``n_max`` is
        feasible at that ``u_T``.

    Raises
    ------
    ValueError
        ``d`` not a whole number of samples, or an order out of range; the message starts with its name.
    """
    plant, ns, slope, acc, ret = _setup(order_track, order_return, plant, dt, v_d, d, u_max, "augment")
    y1 = _y_of_ut(acc.m, 1.0, slope) - _y_of_ut(acc.m, 0.0, slope)
    out = []
    for y in np.asarray(y_grid, float):
        u_t = (y - _y_of_ut(acc.m, 0.0, slope)) / y1
        lens = []
        for sec in (acc, ret):
            n = None
            for k in range(1, n_max + 1):
                aeq, beq, bounds = sec.constraints(k)
                bounds[-1] = (u_t, u_t)
                if rs.lp(aeq, beq, bounds).status == 0:
                    n = k
                    break
            lens.append(n)
        out.append((float(y), lens[0], lens[1]))
    return out


def simulate(u, scale: float = 1.0, tail: int = TAIL, dt: float = DT) -> np.ndarray:
    """Output ``y(0 .. len(u) + tail)`` of the linear PZT with frequencies scaled by ``scale`` (ZOH, from rest).

    Parameters
    ----------
    u : array_like (N,)
        Input samples, V, each held for ``dt``.
    scale : float, optional
        Factor on both mode frequencies (:func:`linear_pzt`), > 0.
    tail : int, optional
        Zero-input samples appended after ``u``.
    dt : float, optional
        Sample period, s.

    Returns
    -------
    ndarray (N + tail + 1,)
        Position ``y(k)``, um, ``y(0) = 0``.

    Raises
    ------
    ValueError
        ``scale`` <= 0 (from :func:`linear_pzt`).
    """
    p = linear_pzt(scale)
    a, b = p.discretize(dt)
    uu = np.concatenate([np.asarray(u, float), np.zeros(tail)])
    x = np.zeros(4)
    y = np.empty(uu.size + 1)
    c = p.c[0]
    y[0] = 0.0
    for k, uk in enumerate(uu):
        x = a @ x + b[:, 0] * uk
        y[k + 1] = c @ x
    return y


def errors(profile: ScanProfile, scale: float) -> tuple[float, float]:
    """(e_t, e_r) of the profile on the plant with frequencies scaled by ``scale`` (module docstring).

    Parameters
    ----------
    profile : ScanProfile
        The designed cycle (:func:`scan_profile`).
    scale : float
        Factor ``lam`` on both mode frequencies, > 0.

    Returns
    -------
    e_t : float
        Largest ``|y(k) - y_ss(k)|`` over the scan samples ``k = N1 .. N1 + Ns``, um (``y_ss`` the perturbed
        plant's steady-state ramp response).
    e_r : float
        Largest ``|y(k)|`` for ``k >= N1 + Ns + N2`` (``TAIL`` samples after the cycle), um.
    """
    y = simulate(profile.u, scale, dt=profile.dt)
    m = rs.RobustModel(linear_pzt(scale), profile.dt)
    j = np.arange(profile.ns + 1)
    r = np.linalg.inv(np.eye(4) - m.A)
    e = (r @ m.B)[:, 0]
    yss = m.C[0] @ (np.outer(e, profile.u_t + profile.slope * j) - (r @ e)[:, None] * profile.slope)
    k = profile.n1 + j
    e_t = float(np.max(np.abs(y[k] - yss)))
    e_r = float(np.max(np.abs(y[profile.n:])))
    return e_t, e_r


def worst_errors(profile: ScanProfile, lambdas=LAMBDAS) -> tuple[float, float]:
    """Worst ``(e_t, e_r)`` over the frequency scales ``lambdas``.

    Parameters
    ----------
    profile : ScanProfile
        The designed cycle (:func:`scan_profile`).
    lambdas : iterable of float, optional
        Frequency scales tried; default ``LAMBDAS`` (21 points in [0.9, 1.1]).

    Returns
    -------
    (float, float)
        ``max e_t`` and ``max e_r`` over ``lambdas`` (:func:`errors`), um.
    """
    et, er = zip(*(errors(profile, s) for s in lambdas))
    return max(et), max(er)


def scan_velocity(profile: ScanProfile) -> np.ndarray:
    """Nominal finite-difference velocity (um/s) over the scan samples.

    Parameters
    ----------
    profile : ScanProfile
        The designed cycle (:func:`scan_profile`).

    Returns
    -------
    ndarray (Ns,)
        ``(y(k + 1) - y(k)) / dt`` for ``k = N1 .. N1 + Ns - 1`` on the nominal plant, um/s.
    """
    y = simulate(profile.u, 1.0, tail=0, dt=profile.dt)
    k = profile.n1 + np.arange(profile.ns + 1)
    return np.diff(y[k]) / profile.dt


# -- the closed loop of Fig. 8 ---------------------------------------------------------------------------------
#: Closed-loop pole choices (continuous equivalents, mapped by z = exp(s dt)): state feedback keeps both modal
#: frequencies and raises their damping to FEEDBACK_ZETA; the observer (plant + ramp input-disturbance model) puts
#: its six poles at OBSERVER_POLES_HZ (frequency, damping) pairs.
#: Chosen on a small grid (damping 0.4-0.8, observer pairs x 0.7-1.5, real pair 300-900 Hz) for the smallest worst
#: scan error over -10 % and +10 %.
FEEDBACK_ZETA = 0.4
OBSERVER_POLES = ((700.0, 0.7), (1200.0, 0.7), (300.0, 0.9))
#: The closed loop's feedforward is the combined-robust profile designed for |u| <= FF_U_MAX, leaving the
#: feedback 10 V of the +-50 V range (the open-loop designs use all of it and would saturate the loop).
FF_U_MAX = 40.0
#: The identified hysteresis's coercive field, relative to the truth's (the cancellation-error model).
CANCELLATION = 0.10
DWELL, CYCLES = 20, 3


def _z_poles(pairs, dt):
    out = []
    for f, z in pairs:
        w = 2.0 * math.pi * f
        s = complex(-z * w, w * math.sqrt(1.0 - z * z))
        out += [np.exp(s * dt), np.exp(np.conj(s) * dt)]
    return np.array(out)


def closed_loop_design(plant=None, dt: float = DT):
    """(A, B, C, K, L) of the Fig. 8 feedback on the nominal ZOH model, augmented with a ramp input disturbance.

    State ``[x (4), d, r]``: ``x(k+1) = A x + B (u + d)``, ``d(k+1) = d + r``, ``r(k+1) = r``, ``y = C x``. The
    disturbance states absorb what the linear model does not know at the plant's input (the hysteresis
    cancellation error, the gain change of the frequency perturbation): ``K = [K_x, 1, 0]`` cancels the estimated
    ``d`` (integral action), ``K_x`` by ``scipy.signal.place_poles`` on ``(A, B)`` at both modal frequencies with
    damping ``FEEDBACK_ZETA``; ``L`` by ``place_poles`` on ``(A', C')`` at ``OBSERVER_POLES`` (Hz, damping).

    Parameters
    ----------
    plant : PZT, optional
        Nominal linear plant (``discretize``, ``c``, ``f_1``, ``f_2``); default Table I's (:func:`linear_pzt`).
    dt : float, optional
        Sample period, s.

    Returns
    -------
    A, B, C : ndarray (6, 6), (6, 1), (1, 6)
        The augmented discrete model.
    K : ndarray (1, 6)
        State-feedback gain ``[K_x, 1, 0]``.
    L : ndarray (6, 1)
        Observer gain.
    """
    from scipy.signal import place_poles

    plant = _DEFAULT_PLANT if plant is None else plant
    a, b = plant.discretize(dt)
    c = plant.c
    kx = place_poles(a, b, _z_poles(((plant.f_1, FEEDBACK_ZETA), (plant.f_2, FEEDBACK_ZETA)), dt)).gain_matrix
    aa = np.zeros((6, 6))
    aa[:4, :4], aa[:4, 4:5] = a, b
    aa[4, 4] = aa[4, 5] = aa[5, 5] = 1.0
    ba = np.vstack([b, np.zeros((2, 1))])
    ca = np.hstack([c, np.zeros((1, 2))])
    ka = np.hstack([kx, [[1.0, 0.0]]])
    la = place_poles(aa.T, ca.T, _z_poles(OBSERVER_POLES, dt)).gain_matrix.T
    return aa, ba, ca, ka, la


def identified_hysteresis(cancellation: float = CANCELLATION):
    """(truth, identified) Preisach models: the identified one has the truth's Gaussian density with the coercive
    field (mean and spread) scaled by ``1 - cancellation`` (the loop ``cancellation`` narrower), normalised to the
    same output span, so the CNIA leaves a cancellation error of about ``cancellation`` x the loop width.

    Parameters
    ----------
    cancellation : float, optional
        Relative narrowing of the identified loop, < 1 (0 gives the truth's density).

    Returns
    -------
    (truth, identified)
        The two Preisach models (:func:`flexctl.hysteresis.preisach_model`), on ``PZT_U_MIN .. PZT_U_MAX`` V.
    """
    truth = hy.preisach_model(*hy.pzt_everett())
    s = 1.0 - cancellation
    mu = hy.GaussianDensity.interaction_coercivity(0.0, 30.0, 4.0 * s, 4.0 * s)
    e = hy.everett_table(mu, hy.PZT_U_MIN, hy.PZT_U_MAX, 64)
    return truth, hy.preisach_model(e * (hy.PZT_SPAN / e[-1, 0]), hy.PZT_U_MIN, hy.PZT_U_MAX)


def closed_loop(profile: ScanProfile | None = None, scale: float = 1.0 + PERTURBATION,
                cancellation: float = CANCELLATION, cycles: int = CYCLES, impl: str = "core",
                feedback: bool = True) -> dict:
    """Simulate Fig. 8 (the default ``scale`` is the paper's +10 % frequency error, K and the zeros fixed).

    ``CommandTable`` (rows ``[u_ff, x_ref]``, end "repeat": the scan line repeats with ``DWELL`` rest samples)
    -> ``StateFeedback`` (observer form on :func:`closed_loop_design`'s model, ``x_ref`` padded with zero
    disturbance states, output clamped to +-U_MAX: the desired linear input ``v``) -> CNIA on the identified
    hysteresis -> the true hysteresis -> the linear PZT with both mode frequencies scaled by ``scale``.
    The loop starts at rest at ``y = 0``: the CNIA's input for ``v = 0`` from negative saturation, the plant at the
    equilibrium of the resulting true output, the observer's ``d`` at it. ``feedback=False`` zeroes K (the open
    loop through the same blocks); ``impl`` "core" (``flexctl._core``) or "reference".

    Cancellation error (the paper's "0.1"): :func:`identified_hysteresis` with ``cancellation = 0.1`` gives a loop
    10 % narrower than the truth's (14.1 V against 15.7 V on a 48 V triangle); ``max |u_c - v|`` over the run is
    about 0.93 V (half the width difference plus the CNIA's 0.2 V tolerance).

    Parameters
    ----------
    profile : ScanProfile, optional
        Feedforward cycle; default the combined-robust ``scan_profile(1, 2, u_max=FF_U_MAX)``.
    scale : float, optional
        Factor on both mode frequencies of the true plant, > 0.
    cancellation : float, optional
        Hysteresis identification error (:func:`identified_hysteresis`).
    cycles : int, optional
        Number of scan cycles (each ``N1 + Ns + N2 + DWELL`` samples) run.
    impl : "core" | "reference", optional
        ``flexctl._core`` or ``flexctl.reference`` blocks.
    feedback : bool, optional
        False zeroes K (open loop through the same blocks).

    Returns
    -------
    dict
        The arrays of the last cycle: ``y``, ``y_d`` (the design output ``C x_ref``), um, ``v``, ``u`` (voltage),
        ``u_c`` (true hysteresis output), V, ``scan`` (mask of the scan samples ``N1 .. N1 + Ns``), and
        ``cancellation_error`` (``max |u_c - v|`` over the whole run, V), ``dt`` (s).

    Raises
    ------
    ValueError
        ``impl`` not "core" or "reference"; the message starts with its name.
    """
    if impl == "core":
        lib = _core
    elif impl == "reference":
        lib = reference
    else:
        raise ValueError(f"impl: expected 'core' or 'reference', got {impl!r}")
    profile = scan_profile(1, 2, u_max=FF_U_MAX) if profile is None else profile
    dt = profile.dt
    u_ff = np.concatenate([profile.u, np.zeros(DWELL)])
    p0 = _DEFAULT_PLANT
    a0, b0 = p0.discretize(dt)
    x_ref = np.zeros((u_ff.size, 4))
    for k in range(1, u_ff.size):
        x_ref[k] = a0 @ x_ref[k - 1] + b0[:, 0] * u_ff[k - 1]
    table = np.column_stack([u_ff, x_ref])
    aa, ba, ca, ka, la = closed_loop_design(p0, dt)
    if not feedback:  # open loop through the same blocks: v = u_ff
        ka = np.zeros_like(ka)
    player = lib.CommandTable(table, dt, end="repeat")
    fb = lib.StateFeedback(aa, ba, ca, ka, la, u_min=-U_MAX, u_max=U_MAX)
    truth, ident = identified_hysteresis(cancellation)
    inv = hy.cnia(ident)
    plant = linear_pzt(scale)
    a, b = plant.discretize(dt)
    c = plant.c[0]
    # start at rest with y = 0: the CNIA's input for v = 0 from negative saturation, applied to both models
    u0 = inv.step(0.0)
    uc0 = truth.apply(u0)
    x = np.linalg.solve(np.eye(4) - a, b[:, 0]) * uc0
    fb.reset(np.concatenate([np.zeros(4), [uc0], np.zeros(aa.shape[0] - 5)]) if aa.shape[0] > 4 else None)
    n = u_ff.size * cycles
    y, v, u, uc = (np.empty(n) for _ in range(4))
    xr = np.zeros((n, aa.shape[0]))
    for k in range(n):
        row = player.step()
        xr[k, :4] = row[1:]
        y[k] = c @ x
        v[k] = fb.step(np.array([y[k]]), xr[k], row[:1])[0]
        u[k] = inv.step(float(v[k]))
        uc[k] = truth.apply(u[k])
        x = a @ x + b[:, 0] * uc[k]
    last = slice(n - u_ff.size, n)
    scan = np.zeros(u_ff.size, bool)
    scan[profile.n1: profile.n1 + profile.ns + 1] = True
    y_d = x_ref @ p0.c[0]
    return {"y": y[last], "y_d": y_d, "v": v[last], "u": u[last], "u_c": uc[last], "scan": scan,
            "cancellation_error": float(np.max(np.abs(uc - v))), "dt": dt}


def closed_loop_errors(result: dict) -> tuple[float, float]:
    """(scan error, transition peak), um: max ``|y - y_d|`` over the scan samples and over the others.

    Parameters
    ----------
    result : dict
        The output of :func:`closed_loop` (``y``, ``y_d``, ``scan``).

    Returns
    -------
    (float, float)
        Max ``|y - y_d|`` over the scan samples and over the other samples of the cycle, um.
    """
    err = np.abs(result["y"] - result["y_d"])
    return float(np.max(err[result["scan"]])), float(np.max(err[~result["scan"]]))
