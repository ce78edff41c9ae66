"""Robust time-optimal and time-energy-optimal command shaping by constrained optimisation.

Xu & Meckl, "Robust time-optimal command shaping for piezoelectric actuators in scanning tunneling microscopy"
(the STM scanner paper): the time-optimal input of a discrete LTI plant ``x(k+1) = A x(k) + B u(k)``,
``y = C x`` (eq. 3) is the shortest ``u(0..N-1)`` with ``|u| <= u_max`` (eq. 5) and, where asked,
``|y(k) - y_d(k)| <= e_t`` (eq. 4) whose constrained least-squares final-state error
``||x(N) - x_f||`` (eq. 6, after Reynolds & Meckl) is zero. Robustness to natural-frequency error (Pao &
Singhose; Bhat & Miu; the paper's eq. 14-17): the input is "m-th order robust" for a mode when the model is
augmented with m repeated copies of that mode and the augmented state also reaches its target. The
time-energy optimum (eq. 19) is ``min 1/2 U'U`` under the same constraints for a given (longer) length.

Conventions (what the paper leaves open)
----------------------------------------
* Discretisation: exact zero-order hold of a continuous ``(a, b, c)`` (Van Loan 1978, one matrix exponential),
  formed in a balanced unit with time in samples (:func:`_balanced`: ``a dt`` and ``b dt`` with the state scaled
  by powers of two), so that a mode enters only through ``wn dt`` and a design holds from the smallest to the
  largest representable frequency; one input (``b`` of shape (n, 1)); the plant must be asymptotically stable
  (no rigid-body mode, as in the paper). Rest states are ``-a^-1 b u``, never ``(I - Ad)^-1 Bd u``.
* Units of the solve: the input in units of ``u_max`` (``|v| <= 1``) and every constraint row of unit norm, so
  that the solvers' absolute tolerances mean the same at every scale.
* Robustification applies the same ``order`` to every oscillatory mode (every complex pole pair of ``a``); real
  poles keep multiplicity one. Two equivalent forms are built, both from the real modal form ``z = T^-1 x``
  (a 2 x 2 block ``M_i = w_i [[-zeta_i, s_i], [-s_i, -zeta_i]]``, ``s_i = sqrt(1 - zeta_i^2)``, per pair):

  - ``method="augment"`` (eq. 14): each pair gets a chain ``c_1' = M_i c_1 + q_i``, ``c_j' = M_i c_j +
    c_(j-1)`` of ``order`` repeated copies driven by the physical modal coordinate ``q_i`` (the real Jordan
    chain: ``c_j = q_i / (s - p_i)^j``).
  - ``method="derivative"``: the sensitivities ``E_j = (w_i^j / j!) d^j q_i / dw_i^j`` of the modal
    coordinate with respect to that mode's natural frequency at fixed damping (``dM_i/dw_i = M_i / w_i``,
    ``d^2 M_i/dw_i^2 = 0``): ``E_j' = M_i E_j + M_i E_(j-1)``. Forcing them to their targets sets the
    derivatives of the final state with respect to each ``w_i`` to zero up to ``order``.

  By Leibniz' rule on ``q_i = beta_i / (s - p_i(w_i))`` the two constraint sets span the same space, so the
  feasible sets, the minimal ``N`` and the unique energy optimum agree (tested to 1e-6).
* Targets of the augmented states are the augmented system's own equilibrium for the held input (rest states)
  or its steady state under a ramp input (velocity tracking, eq. 16-17): :meth:`RobustModel.equilibrium`,
  :meth:`RobustModel.ramp_state`. For ``order > 0`` the initial and final physical states must therefore be
  rest states (equilibria for a constant input): a ValueError names ``x0`` / ``xf`` otherwise.
* ``N`` search: the smallest ``N`` in ``n_min..n_max`` for which HiGHS (``scipy.optimize.linprog``) finds the
  equality-and-bounds problem feasible; ``N - 1`` is then infeasible by the solver's own status (2), recorded
  in :attr:`Design.status_below`. The returned input is
  the unique least-energy input among those reaching the target in ``N`` steps (``scipy.optimize.minimize``,
  SLSQP, started from the LP vertex, ``ftol`` 1e-10; its result is accepted when it meets the scaled constraints
  to 1e-7, since SLSQP may stop at the optimum with "positive directional derivative", else the LP vertex is
  kept): the LP vertex is not unique, this choice is deterministic and smooth.
  :attr:`Design.residual` is the eq. 6 objective ``||z(N) - z_f||`` of the returned input (augmented state);
  :func:`least_squares_residual` evaluates eq. 6 by ``scipy.optimize.lsq_linear`` for any ``N``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from . import _validate as v

__all__ = [
    "RobustModel",
    "Design",
    "robust_time_optimal",
    "energy_optimal",
    "least_squares_residual",
]

#: linprog status for "infeasible".
LP_INFEASIBLE = 2


def _continuous(plant):
    if hasattr(plant, "a") and hasattr(plant, "b") and hasattr(plant, "c"):
        a, b, c = plant.a, plant.b, plant.c
    else:
        try:
            a, b, c = plant
        except (TypeError, ValueError):
            raise TypeError("plant: expected an object with a, b, c or a tuple (a, b, c)") from None
    a = np.atleast_2d(np.asarray(a, dtype=np.float64))
    b = np.asarray(b, dtype=np.float64).reshape(a.shape[0], -1)
    c = np.asarray(c, dtype=np.float64).reshape(-1, a.shape[0])
    if a.shape[0] != a.shape[1] or b.shape[1] != 1:
        raise ValueError("plant: expected a square a and a single input (b of shape (n, 1))")
    if not (v.all_finite(a, b, c)):
        raise ValueError("plant: a, b, c must be finite")
    return a, b, c


def _modal(a):
    """(T, blocks): ``T^-1 a T`` block diagonal; blocks = list of (slice, w, zeta) for complex pairs, or
    (slice, None, None) for real poles."""
    lam, vec = np.linalg.eig(a)
    cols, blocks, used = [], [], np.zeros(lam.size, bool)
    order = np.argsort(np.abs(lam), kind="stable")
    for i in order:
        if used[i]:
            continue
        used[i] = True
        if abs(lam[i].imag) > 1e-9 * abs(lam[i]):  # relative: a pair at any frequency
            j = min((k for k in range(lam.size) if not used[k]), key=lambda k: abs(lam[k] - np.conj(lam[i])))
            used[j] = True
            li, vi = (lam[i], vec[:, i]) if lam[i].imag > 0 else (lam[j], vec[:, j])
            w = abs(li)
            blocks.append((slice(len(cols), len(cols) + 2), w, -li.real / w))
            cols += [vi.real, vi.imag]
        else:
            blocks.append((slice(len(cols), len(cols) + 1), None, None))
            cols.append(vec[:, i].real)
    return np.column_stack(cols), blocks


def _balanced(a, b, c, dt):
    """The plant in the design's working unit: ``(a_s, b_s, c_s, d)`` with ``a_s = dt D^-1 a D``,
    ``b_s = dt D^-1 b``, ``c_s = c D``, time in samples and ``D = diag(d)`` the powers of two that balance ``a``
    (Parlett & Reinsch 1969, LAPACK ``dgebal``; exact, so ``x = D x_s`` loses nothing). The ZOH at ``dt`` of
    ``(a, b)`` is exactly ``D`` times the ZOH at step 1 of ``(a_s, b_s)``: ``exp(a dt) = D exp(a_s) D^-1`` and
    ``int_0^dt exp(a s) ds b = D int_0^1 exp(a_s r) dr b_s`` (substitute ``s = r dt``). A mode ``wn`` thus enters
    only as ``wn dt`` (rad per sample), and the design at ``(wn, dt)`` is the design at ``(1, wn dt)``."""
    from scipy.linalg import matrix_balance

    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy casts the unused permutation vector (NaN with permute=False)
        _, (d, _) = matrix_balance(a, permute=False, separate=True)
        a_s = (a / d[:, None]) * d[None, :] * dt
        b_s = (b / d[:, None]) * dt
    if not (np.all(np.isfinite(a_s)) and np.all(np.isfinite(b_s))):
        raise ValueError(f"dt: a dt or b dt overflows at dt = {dt!r} (the plant moves past the largest float "
                         "within one sample)")
    # one more power of two on the whole state, so that b_s is of unit size: states in units of the input
    big = float(np.max(np.abs(b_s)))
    if big > 0.0:
        k = math.frexp(big)[1]
        d2 = np.ldexp(d, k)
        if np.all(np.isfinite(d2)) and np.all(d2 > 0.0):
            b_s, d = np.ldexp(b_s, -k), d2
    return a_s, b_s, c * d[None, :], d


def _zoh_unit(m, bm):
    """``(exp(m), phi_1(m))``, ``phi_1(m) = int_0^1 exp(m r) dr``, from one exponential of
    ``[[m, I], [0, 0]]`` (Van Loan 1978): the ZOH at step 1 is ``(exp(m), phi_1(m) bm)`` and
    ``I - exp(m) = -m phi_1(m)`` holds without the cancellation of forming ``I - exp(m)``."""
    from scipy.linalg import expm

    n = m.shape[0]
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n], big[:n, n:] = m, np.eye(n)
    with np.errstate(all="ignore"):
        e = expm(big)
    ad, phi = e[:n, :n], e[:n, n:]
    if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(phi))):
        raise ValueError("dt: the zero-order-hold discretisation is not finite at this sample period")
    return ad, phi, phi @ bm


def _steady(m, phi, e):
    """``(I - exp(m))^-1 e = -(m phi_1(m))^-1 e`` (the two commute)."""
    return np.linalg.solve(-(m @ phi), e)


class RobustModel:
    """The discrete design model of a continuous single-input plant: exact ZOH at ``dt`` of the plant
    (``A, B, C``) and of its robustified augmentation (``Ad, Bd``, ``order`` and ``method`` as in the module
    docstring; ``order = 0`` is the plant itself, ``Ad = A``).

    Every matrix is formed in the balanced unit of :func:`_balanced` (time in samples, the state scaled by
    powers of two), so that the model depends on a mode's ``wn`` only through ``wn dt``: ``A``, ``B`` and (for
    ``order = 0``) ``Ad``, ``Bd`` are that unit's matrices scaled back exactly; for ``order > 0`` the augmented
    state is in the modal coordinates of the balanced unit. Rest states are ``-a^-1 b u`` (no ``I - Ad`` is
    inverted: it is singular to rounding when ``wn dt`` is small)."""

    def __init__(self, plant, dt: float, order: int = 0, method: str = "augment"):
        a, b, c = _continuous(plant)
        self.dt = v.positive(dt, "dt")
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 0 <= order <= 3:
            raise ValueError(f"order: expected 0, 1, 2 or 3, got {order!r}")
        if method not in ("augment", "derivative"):
            raise ValueError(f"method: expected 'augment' or 'derivative', got {method!r}")
        self.order, self.method = int(order), method
        a_s, b_s, self._c_s, d = _balanced(a, b, c, self.dt)
        self._d = d
        if np.max(np.linalg.eigvals(a_s).real) >= 0.0:
            raise ValueError("plant: the plant must be asymptotically stable (no rigid-body mode)")
        self._a_s, self._b_s = a_s, b_s
        self._ad_s, phi, self._bd_s = _zoh_unit(a_s, b_s)
        if np.max(np.abs(np.linalg.eigvals(self._ad_s))) >= 1.0:
            raise ValueError(f"dt: at dt = {self.dt!r} the plant's slowest pole moves less than the rounding of "
                             "one sample (exp(p dt) rounds to 1): use a longer sample period")
        self._e_s = -np.linalg.solve(a_s, b_s[:, 0])  # physical rest state of u = 1, balanced unit
        self._re_s = _steady(a_s, phi, self._e_s)
        self.A = self._ad_s * d[:, None] / d[None, :]
        self.B = self._bd_s * d[:, None]
        self.C = c
        n = a.shape[0]
        if self.order == 0:
            self.Ad, self.Bd = self.A, self.B
            self._e, self._re = self._e_s * d, self._re_s * d
            self._to_aug = np.eye(n)
        else:
            t, blocks = _modal(a_s)
            tinv = np.linalg.inv(t)
            m0, b0 = tinv @ a_s @ t, tinv @ b_s
            extra = [(s, w) for s, w, _ in blocks if w is not None]
            na = n + 2 * self.order * len(extra)
            ma = np.zeros((na, na))
            ba = np.zeros((na, 1))
            ma[:n, :n], ba[:n] = m0, b0
            pos = n
            for s, _ in extra:
                blk = m0[s, s]
                prev = s
                for _j in range(self.order):
                    cur = slice(pos, pos + 2)
                    ma[cur, cur] = blk
                    ma[cur, prev] = np.eye(2) if self.method == "augment" else blk
                    prev, pos = cur, pos + 2
            self._to_aug = tinv / d[None, :]
            self.Ad, phi_a, self.Bd = _zoh_unit(ma, ba)
            self._e = -np.linalg.solve(ma, ba[:, 0])
            self._re = _steady(ma, phi_a, self._e)
        self.nz = self.Ad.shape[0]
        self._pow = [np.eye(self.nz)]
        self._cols = []

    # -- targets ------------------------------------------------------------------------------------------
    def equilibrium(self, u: float) -> np.ndarray:
        """Augmented rest state for the constant input ``u``: ``(I - Ad)^-1 Bd u``."""
        return self._e * float(u)

    def ramp_state(self, u0: float, slope: float, j: float = 0.0) -> np.ndarray:
        """Augmented steady state under the ramp input ``u(k0 + i) = u0 + slope i``, at ``k0 + j``:
        ``e (u0 + slope j) - (I - Ad)^-1 e slope`` with ``e = (I - Ad)^-1 Bd`` (the discrete eq. 16-17)."""
        return self._e * (u0 + slope * j) - self._re * slope

    def physical_ramp_state(self, u0: float, slope: float, j: float = 0.0) -> np.ndarray:
        """The plant's own steady state under the same ramp (physical coordinates)."""
        return (self._e_s * (u0 + slope * j) - self._re_s * slope) * self._d

    def rest_input(self, x, name: str) -> float:
        """The constant input whose equilibrium is the physical state ``x`` (ValueError naming ``name`` if none).

        Decided in the balanced unit (``x_s = D^-1 x``, exact), where the components are commensurate: ``x`` is a
        rest state when ``x_s`` lies within ``1e-9 |x_s|`` of the line of ``e_s = -a_s^-1 b_s``, a margin far
        above the rounding of ``e_s`` (a few ``eps`` times the condition number of ``a_s``)."""
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        n = self.A.shape[0]
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"{name}: expected {n} finite state components")
        xs = x / self._d
        g = self._e_s
        gmax, xmax = np.max(np.abs(g)), np.max(np.abs(xs))
        if xmax == 0.0:
            return 0.0
        gn, xn = g / gmax, xs / xmax  # unit scale: the dot products cannot over- or underflow
        c = float(gn @ xn / (gn @ gn))  # x_s = c (xmax / gmax) g along the line
        if np.linalg.norm(gn * c - xn) > 1e-9 * np.linalg.norm(xn):
            raise ValueError(f"{name}: robust designs (order > 0) need a rest state (an equilibrium for a "
                             "constant input)")
        with np.errstate(over="ignore"):
            u = c * (xmax / gmax)
        if not np.isfinite(u):
            raise ValueError(f"{name}: its rest input overflows (the state is beyond the plant's reach)")
        return float(u)

    def augmented_state(self, x, name: str) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        if self.order == 0:
            if x.shape != (self.A.shape[0],) or not np.all(np.isfinite(x)):
                raise ValueError(f"{name}: expected {self.A.shape[0]} finite state components")
            return x.copy()
        return self.equilibrium(self.rest_input(x, name))

    # -- the lifted map -----------------------------------------------------------------------------------
    def power(self, k: int) -> np.ndarray:
        while len(self._pow) <= k:
            self._pow.append(self.Ad @ self._pow[-1])
        return self._pow[k]

    def lifted(self, n: int) -> np.ndarray:
        """``Phi`` (nz x n) with ``z(n) = Ad^n z(0) + Phi u``: column k is ``Ad^(n-1-k) Bd``."""
        while len(self._cols) < n:
            self._cols.append((self.power(len(self._cols)) @ self.Bd)[:, 0])
        return np.column_stack(self._cols[:n][::-1]) if n else np.zeros((self.nz, 0))

    def outputs(self, n: int, x0, samples) -> tuple[np.ndarray, np.ndarray]:
        """(G, h) with the nominal plant's ``y(k) = G[i] u + h[i]`` for ``k = samples[i] <= n``."""
        x0 = np.asarray(x0, dtype=np.float64).reshape(-1) / self._d  # the balanced unit: C A^k = c_s Ad_s^k D^-1
        c = self._c_s[0]
        g = np.zeros((len(samples), n))
        h = np.zeros(len(samples))
        mk = [c]
        for _ in range(max(samples, default=0)):
            mk.append(mk[-1] @ self._ad_s)  # c_s Ad_s^k
        cb = [m @ self._bd_s[:, 0] for m in mk]
        for i, k in enumerate(samples):
            h[i] = mk[k] @ x0
            for j in range(k):
                g[i, j] = cb[k - 1 - j]
        return g, h


@dataclass(frozen=True)
class Design:
    """A designed input: ``u`` (N,), ``n`` = N, ``residual`` (eq. 6 objective ``||z(N) - z_f||`` of ``u``),
    ``status_below``: linprog's status for ``N - 1`` steps (2 = infeasible; -1 when ``N - 1`` < ``n_min``),
    ``order``, ``method``; ``extra``: free-form details (empty here)."""

    u: np.ndarray
    n: int
    residual: float
    status_below: int
    order: int = 0
    method: str = "augment"
    extra: dict = field(default_factory=dict)


def _normalise(aeq, beq):
    """Rows of ``aeq v = beq`` scaled to unit 2-norm (the norm taken of the row divided by its largest entry,
    so that it neither overflows nor underflows); zero rows kept."""
    big = np.max(np.abs(aeq), axis=1) if aeq.shape[1] else np.zeros(aeq.shape[0])
    big[big == 0.0] = 1.0
    s = big * np.linalg.norm(aeq / big[:, None], axis=1)
    s[s == 0.0] = 1.0
    with np.errstate(over="ignore"):
        return aeq / s[:, None], beq / s


def _unit(aeq, beq, u_max, aub=None, bub=None):
    """The problem in units of the actuator limit: ``v = u / u_max`` in ``[-1, 1]``, rows of unit norm. The
    solvers' absolute tolerances (HiGHS's 1e-7 primal feasibility, :func:`_ok`'s) then mean the same at every
    ``u_max`` (HiGHS also reads bounds beyond 1e20 as infinite). None when a target is beyond any float multiple
    of ``u_max`` (so beyond reach: ``|row v| <= sqrt(n)``)."""
    with np.errstate(over="ignore"):
        an, bn = _normalise(aeq, beq / u_max)
        if aub is not None:
            aub, bub = _normalise(aub, bub / u_max)
    if not np.all(np.isfinite(bn)) or (aub is not None and not np.all(np.isfinite(bub))):
        return None
    return an, bn, [(-1.0, 1.0)] * aeq.shape[1], aub, bub


def lp(aeq, beq, bounds, aub=None, bub=None, c=None):
    """HiGHS on ``min c'v`` s.t. ``aeq v = beq`` (rows scaled), bounds, ``aub v <= bub``: the scipy result."""
    aeq, beq = _normalise(aeq, beq)
    nvar = aeq.shape[1]
    c = np.zeros(nvar) if c is None else c
    return optimize.linprog(c, A_ub=aub, b_ub=bub, A_eq=aeq, b_eq=beq, bounds=bounds, method="highs")


def min_energy(aeq, beq, bounds, aub=None, bub=None, x0=None, weight=None):
    """``min 1/2 v' W v`` s.t. the same constraints (SLSQP, W diagonal ``weight``, default 1)."""
    aeq, beq = _normalise(aeq, beq)
    nvar = aeq.shape[1]
    wgt = np.ones(nvar) if weight is None else np.asarray(weight, float)
    cons = [{"type": "eq", "fun": lambda x: aeq @ x - beq, "jac": lambda x: aeq}]
    if aub is not None and len(bub):
        cons.append({"type": "ineq", "fun": lambda x: bub - aub @ x, "jac": lambda x: -aub})
    x0 = np.zeros(nvar) if x0 is None else np.asarray(x0, float)
    res = optimize.minimize(lambda x: 0.5 * np.sum(wgt * x * x), x0, jac=lambda x: wgt * x, bounds=bounds,
                            constraints=cons, method="SLSQP", options={"maxiter": 500, "ftol": 1e-10})
    return res


def _problem(model, z0, zf, n, u_max, track, x0_phys):
    """Equality (Phi, zf - Ad^n z0), bounds and the tracking inequalities for ``n`` steps."""
    aeq = model.lifted(n)
    beq = zf - model.power(n) @ z0
    bounds = [(-u_max, u_max)] * n
    aub = bub = None
    if track is not None:
        samples, yd, et = track
        g, h = model.outputs(n, x0_phys, samples)
        et = np.broadcast_to(np.asarray(et, float), yd.shape)
        aub = np.vstack([g, -g])
        bub = np.concatenate([yd + et - h, -(yd - et - h)])
    return aeq, beq, bounds, aub, bub


def _track(track, name="track"):
    if track is None:
        return None
    try:
        samples, yd, et = track
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected (samples, y_d, e_t)") from None
    samples = [int(k) for k in np.asarray(samples).reshape(-1)]
    yd = np.asarray(yd, dtype=np.float64).reshape(-1)
    if len(samples) != yd.size or any(k < 0 for k in samples) or not np.all(np.isfinite(yd)):
        raise ValueError(f"{name}: samples must be >= 0 and y_d finite, of equal length")
    if not np.all(np.asarray(et, float) >= 0):
        raise ValueError(f"{name}: e_t must be >= 0")
    return samples, yd, et


def time_optimal_states(model: RobustModel, z0, zf, u_max: float, n_min: int = 1, n_max: int = 400,
                        track=None, x0_phys=None) -> Design:
    """The time-optimal design between augmented states ``z0`` and ``zf`` (the engine of
    :func:`robust_time_optimal`): smallest feasible ``N`` by linprog, the least-energy input at that ``N``."""
    u_max = v.positive(u_max, "u_max")
    x0_phys = np.zeros(model.A.shape[0]) if x0_phys is None else x0_phys
    if track is not None:
        n_min = max(n_min, max(track[0], default=0))
    status_below = -1
    for n in range(max(1, n_min), n_max + 1):
        aeq, beq, _, aub, bub = _problem(model, z0, zf, n, u_max, track, x0_phys)
        unit = _unit(aeq, beq, u_max, aub, bub)
        if unit is None:
            status_below = LP_INFEASIBLE
            continue
        res = lp(*unit)
        if res.status == 0:
            sol = min_energy(*unit, x0=res.x)
            u = (sol.x if _ok(sol.x, *unit) else res.x) * u_max
            return Design(np.asarray(u), n, _residual(aeq, u, beq), status_below, model.order, model.method)
        status_below = int(res.status)
    raise ValueError(f"n_max: no feasible input within {n_max} steps")


def _residual(aeq, u, beq):
    """``||aeq u - beq||`` without overflow or underflow in the norm."""
    r = aeq @ u - beq
    big = float(np.max(np.abs(r))) if r.size else 0.0
    return big * float(np.linalg.norm(r / big)) if big > 0.0 and math.isfinite(big) else big


def _ok(u, aeq, beq, bounds, aub, bub, tol=1e-7):
    an, bn = _normalise(aeq, beq)
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    good = np.all(np.abs(an @ u - bn) <= tol * (1.0 + np.abs(bn))) and np.all(u >= lo - tol) and np.all(u <= hi + tol)
    if aub is not None:
        good = good and np.all(aub @ u <= bub + tol * (1.0 + np.abs(bub)))
    return bool(good)


def _augmented(plant, dt, order, method, x0, xf):
    """The robust model of ``plant`` and the augmented initial and final states of the public designers."""
    model = RobustModel(plant, dt, order, method)
    return model, model.augmented_state(x0, "x0"), model.augmented_state(xf, "xf")


# The parameters robust_time_optimal, energy_optimal and least_squares_residual share (numpy style, indented as
# their docstrings), put in place of "{plant_to_dt}" by _shared_params.
_PLANT_TO_DT = """plant : object with continuous ``a``, ``b``, ``c`` (e.g. :class:`flexctl.papers.plants.PZT`) or a tuple
        Single-input, asymptotically stable; discretised by exact ZOH at ``dt``.
    x0, xf : array (n,)
        Physical initial and final states; for ``order > 0`` both must be rest states.
    u_max : float
        Actuator limit ``|u| <= u_max`` (eq. 5), in the plant's input units, > 0.
    dt : float
        Sample period, s, > 0."""


def _shared_params(f):
    f.__doc__ = f.__doc__.replace("{plant_to_dt}", _PLANT_TO_DT)
    return f


def robust_time_optimal(plant, x0, xf, u_max: float, dt: float, order: int = 0, track=None,
                        method: str = "augment", n_min: int = 1, n_max: int = 400) -> Design:
    """Shortest input with ``|u| <= u_max`` taking the plant from ``x0`` to ``xf`` (eq. 3-6), ``order``-th order
    robust to natural-frequency error (eq. 14-17), optionally with tracking constraints.

    Parameters
    ----------
    plant : object with continuous ``a``, ``b``, ``c`` (e.g. :class:`flexctl.papers.plants.PZT`) or a tuple
        Discretised by exact ZOH at ``dt``.
    x0, xf : array (n,)
        Physical initial and final states; for ``order > 0`` both must be rest states, and the input is
        understood to be held at ``xf``'s rest input after ``N``.
    track : (samples, y_d, e_t), optional
        ``|y(k) - y_d| <= e_t`` (eq. 4) at the sample indices ``k`` (``0 <= k <= N``; ``N`` starts at the last).
    method : "augment" | "derivative"
        Repeated-mode augmentation or derivative constraints (module docstring); they agree.

    Returns a :class:`Design` (input, ``N``, eq. 6 residual, linprog's status for ``N - 1``).
    """
    model, z0, zf = _augmented(plant, dt, order, method, x0, xf)
    return time_optimal_states(model, z0, zf, u_max, n_min, n_max, _track(track), np.asarray(x0, float))


@_shared_params
def energy_optimal(plant, x0, xf, u_max: float, dt: float, n_steps: int, order: int = 0, track=None,
                   method: str = "augment") -> Design:
    """Time-energy optimum (eq. 19): ``min 1/2 U'U`` subject to the (augmented) final state, ``|u| <= u_max``
    and the tracking tolerance, for the given ``n_steps`` (the speed/smoothness knob ``k_r``).

    Parameters
    ----------
    {plant_to_dt}
    n_steps : int
        Input length ``N`` (``k_r``), >= 1.
    order : int, optional
        Robustness order 0-3 to natural-frequency error (eq. 14-17), applied to every oscillatory mode.
    track : (samples, y_d, e_t), optional
        ``|y(k) - y_d| <= e_t`` (eq. 4) at the sample indices ``k`` (``0 <= k <= n_steps``).
    method : "augment" | "derivative", optional
        Repeated-mode augmentation or derivative constraints (module docstring); they agree.

    Returns
    -------
    Design
        The least-energy input (``n_steps``,), ``n = n_steps``, its eq. 6 residual; ``status_below`` is -1.

    Raises
    ------
    ValueError
        ``n_steps`` when the constraints cannot be met in that many steps (linprog's verdict) or SLSQP does not
        converge; ``plant``, ``dt``, ``order``, ``method``, ``x0`` / ``xf``, ``u_max`` or ``track`` out of range;
        the message starts with its name.
    TypeError
        ``plant`` or ``track`` of the wrong form.
    """
    model, z0, zf = _augmented(plant, dt, order, method, x0, xf)
    return energy_optimal_states(model, z0, zf, u_max, n_steps, _track(track), np.asarray(x0, float))


def energy_optimal_states(model: RobustModel, z0, zf, u_max: float, n_steps: int, track=None,
                          x0_phys=None) -> Design:
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps: expected an integer >= 1, got {n_steps!r}")
    u_max = v.positive(u_max, "u_max")
    x0_phys = np.zeros(model.A.shape[0]) if x0_phys is None else x0_phys
    aeq, beq, _, aub, bub = _problem(model, z0, zf, int(n_steps), u_max, track, x0_phys)
    unit = _unit(aeq, beq, u_max, aub, bub)
    res = lp(*unit) if unit is not None else None
    if res is None or res.status != 0:
        raise ValueError(f"n_steps: the constraints cannot be met in {n_steps} steps (linprog status "
                         f"{LP_INFEASIBLE if res is None else res.status})")
    sol = min_energy(*unit, x0=res.x)
    if not _ok(sol.x, *unit):
        raise ValueError(f"n_steps: the energy optimisation did not converge ({sol.message})")
    u = sol.x * u_max
    return Design(u, int(n_steps), _residual(aeq, u, beq), -1, model.order, model.method)


@_shared_params
def least_squares_residual(plant, x0, xf, u_max: float, dt: float, n_steps: int, order: int = 0,
                           method: str = "augment") -> tuple[float, np.ndarray]:
    """Eq. 6 with the actuator limit only: ``min ||z(N) - z_f||`` over ``|u| <= u_max``
    (``scipy.optimize.lsq_linear``, BVLS).

    Parameters
    ----------
    {plant_to_dt}
    n_steps : int
        Input length ``N``.
    order : int, optional
        Robustness order 0-3 (eq. 14-17); ``z`` is the augmented state.
    method : "augment" | "derivative", optional
        Repeated-mode augmentation or derivative constraints (module docstring).

    Returns
    -------
    residual : float
        ``||z(N) - z_f||`` of ``u`` (unscaled rows; 0 when ``N`` steps suffice).
    u : ndarray (N,)
        The bounded least-squares input.

    Raises
    ------
    ValueError
        ``plant``, ``dt``, ``order``, ``method``, ``x0`` / ``xf`` or ``u_max`` out of range; the message starts
        with its name.
    TypeError
        ``plant`` of the wrong form.
    """
    model, z0, zf = _augmented(plant, dt, order, method, x0, xf)
    u_max = v.positive(u_max, "u_max")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps: expected an integer >= 1, got {n_steps!r}")
    lifted, target = model.lifted(int(n_steps)), zf - model.power(int(n_steps)) @ z0
    unit = _unit(lifted, target, u_max)
    if unit is None:
        raise ValueError(f"u_max: the target is more than a float's range of u_max = {u_max!r} away")
    aeq, beq = unit[:2]
    u = optimize.lsq_linear(aeq, beq, bounds=(-1.0, 1.0), method="bvls", tol=1e-13).x * u_max
    return _residual(lifted, u, target), u


def final_state_error(plant, u, dt: float, x0=None, u_after: float = 0.0) -> np.ndarray:
    """Physical final state ``x(N)`` minus the rest state of ``u_after`` for ``u`` applied to ``plant``."""
    m = RobustModel(plant, dt)  # the balanced unit (time in samples): no I - Ad to invert
    x = np.zeros(m.A.shape[0]) if x0 is None else np.asarray(x0, float) / m._d
    for uk in np.asarray(u, float):
        x = m._ad_s @ x + m._bd_s[:, 0] * uk
    return (x - m._e_s * u_after) * m._d


