"""Rotating hub with a flexible beam (Jalili & Olgac (1998), sec. 4.1 and Appendices A/B; Chang & Jayasuriya).

A rigid hub of inertia ``I_hub`` and radius ``r0`` turns in the horizontal plane under a torque ``T``;
a uniform Euler-Bernoulli beam of length ``L`` is clamped to its rim. The transverse deflection in
the rotating frame is ``u_y(x, t) = sum_j q_j(t) phi_j(x)`` with ``phi_j`` the clamped-free modes,
normalised so that ``integral_0^L phi_j^2 dx = 1``; longitudinal motion is neglected (Jalili & Olgac 1998, eq. A4
with ``f_i = 0``). From the energies (A1, A2), with ``rho A`` the mass per unit length,

    KE = 1/2 I_t theta'^2 + 1/2 rho A [theta'^2 sum q_j^2 + sum q_j'^2 + 2 theta' sum b_j q_j']
    PE = 1/2 rho A sum w_j^2 q_j^2,

and Lagrange's equations give (A5, A6)

    q_i'' + (w_i^2 - theta'^2) q_i = -b_i theta''                                    i = 1..n
    (I_t/(rho A) + sum q_j^2) theta'' + 2 theta' sum q_j q_j' + sum b_j q_j'' = T/(rho A)

    b_j = integral_0^L (r0 + x) phi_j dx                                             (A8)
    w_j^2 = E I/(rho A) integral_0^L (phi_j'')^2 dx = (beta_j)^4 E I/(rho A)         (A7)
    I_t = I_hub + rho A ((r0 + L)^3 - r0^3)/3                                        (A9)

State ``[theta, q_1..q_n, theta', q_1'..q_n']`` (the paper's eq. 26 ordering), input ``T`` in N m.

Two conserved quantities follow from the Lagrangian and are exposed for checking: theta is cyclic,
so the angular momentum about the hub axis ``H = dKE/dtheta' = I_t theta' + rho A (theta' sum q^2 +
sum b q')`` obeys ``H' = T``; the Lagrangian has no explicit time, so the energy ``KE + PE`` obeys
``E' = T theta'``.

Values illegible in the paper, and what this module uses
-------------------------------------------------
* Equations 16 and A5-A11 are garbled; the equations above were re-derived from A1-A4 and agree
  with the legible fragments. In particular the paper's A10/A11 denominator
  ``C_p = I_t/(rho A) + sum (q_j^2 - b_j^2)`` is exactly what eliminating ``q''`` gives below.
* A7: the bracket is lost; the Rayleigh quotient ``E I/(rho A) int phi''^2`` is the only form that is
  dimensionally right and equals ``beta^4 E I/(rho A)`` for these normalised modes.
* A9: ``r]]`` read as ``r0^3`` (the hub-to-tip inertia of a uniform beam about the hub axis).
* Table B: the width's exponent is lost (``7 x 10^-?``). ``width = 8e-4`` m is chosen because
  ``h width^3 / 12 = 8.533e-13`` m^4 exactly (the tabulated area moment); ``h width = 1.6e-5`` then
  differs from the tabulated ``A = 1.56e-5`` by 2.5 % (``width = 7.8e-4`` would match ``A`` instead,
  which may be what the ``7`` is). The dynamics use ``area`` and ``area_moment`` as tabulated; ``h``
  and ``width`` are kept only as documented attributes.
* Exponents read as kg/m^3, 71e9 N/m^2, 8.533e-13 m^4, 0.1988e-2 and 0.2087e-2 kg m^2.
* The tabulated beam mass moment of inertia, 0.1988e-2 kg m^2, does not follow from ``rho``,
  ``area`` and ``L`` (A9's beam term is 3.69e-3, and even ``rho A L^3/3`` is 2.68e-3). It is kept as
  ``I_beam_table`` and used only in ``I_rigid_nominal = I_hub + I_beam_table = 4.075e-3``, the
  paper's rigid-body model (and SMCPE's nominal inertia in the hub-beam demo). The plant itself
  uses A9, ``I_total = 5.777e-3``: only that value makes the modal decomposition consistent
  (``I_high_frequency = I_total - rho A sum b_j^2 >= I_hub`` by Bessel's inequality).
* The mode-shape sign is fixed by ``phi_j''(0) > 0``, i.e. ``phi_j = (cosh - cos - sigma (sinh - sin))
  / sqrt(L)``; then every ``b_j > 0`` and the tip values ``phi_j(L)`` alternate in sign.

With the defaults (n = 3): ``beta_j L`` = 1.8751, 4.6941, 7.8548; ``w_j`` = 12.731, 79.781,
223.390 rad/s; ``b_j`` = 0.28661, 0.06096, 0.02667; ``phi_j(L) = +-2/sqrt(L)``; ``I_total`` = 5.7773e-3,
``I_high_frequency`` = 2.1173e-3 kg m^2; free-hub linear modes 20.128, 82.757, 224.996 rad/s.

Limitation inherited from the paper: without the longitudinal (foreshortening) coordinate the model
has centrifugal *softening* ``-theta'^2 q_i`` and no geometric stiffening, so it is only physical for
``|theta'|`` well below ``w_1`` (12.7 rad/s); above it the first mode diverges transiently. The
paper's gamma = 1 slew (bang-bang +-1 N m over t_s = 0.16 s) asks for 19.6 rad/s at its peak and the hub
reaches 15.6 rad/s under TO-SMCPE, where the model predicts tip deflections above 1 m for a 0.575 m
beam: read such results as the model's, not a beam's.
"""

from __future__ import annotations

import math
from operator import mul

import numpy as np
from scipy.linalg import eigh
from scipy.optimize import brentq

from ... import _validate as v
from ...interop import state_space
from ._lti import zoh

#: The constructor's defaults (the paper's Table B values): the reference scale for naming a parameter.
_DEFAULTS = dict(rho=2710.0, E=71e9, L=0.575, area=1.56e-5, area_moment=8.533e-13, I_hub=0.2087e-2,
                 I_beam_table=0.1988e-2, r0=0.065)

# RK4's stability limit on the imaginary axis, |lambda h| < 2 sqrt(2).
_RK4_LIMIT = 2.0 * math.sqrt(2.0)


def clamped_free_eigenvalues(n_modes: int) -> np.ndarray:
    """The first ``n_modes`` roots ``beta_j L`` of ``cos(z) cosh(z) = -1`` (clamped-free beam).

    Solved as ``cos z + 1/cosh z = 0`` (same roots, no overflow); the j-th root lies in
    ``((j - 1) pi, j pi)``, where that function changes sign once.
    """
    n = v.integer(n_modes, "n_modes", 1)

    def g(z: float) -> float:
        return math.cos(z) + 1.0 / math.cosh(z) if z < 700.0 else math.cos(z)

    return np.array(
        [brentq(g, (j - 1) * math.pi, j * math.pi, xtol=1e-15, rtol=1e-15) for j in range(1, n + 1)]
    )


class HubBeam:
    """Nonlinear rotating hub-beam plant (Jalili & Olgac (1998) eq. 16 / A5-A6), RK4 with ZOH torque.

    Parameters
    ----------
    n_modes : int
        Number of clamped-free modes kept (>= 1). Jalili & Olgac (1998): 3.
    rho : float
        Beam density, kg/m^3. Jalili & Olgac (1998), Table B: 2710 (aluminium).
    E : float
        Young's modulus, N/m^2. Jalili & Olgac (1998), Table B: 71e9.
    h : float
        Beam height, m. Jalili & Olgac (1998), Table B: 2e-2. Informational (the dynamics use ``area``
        and ``area_moment``).
    width : float
        Beam width, m. Not legible in the paper; 8e-4 gives ``h width^3/12 = area_moment``. Informational.
    L : float
        Beam length, m. Jalili & Olgac (1998), Table B: 0.575.
    area : float
        Cross-section area ``A``, m^2. Jalili & Olgac (1998), Table B: 1.56e-5.
    area_moment : float
        Area moment of inertia ``I`` about the bending axis, m^4. Jalili & Olgac (1998), Table B: 8.533e-13.
    I_hub : float
        Hub mass moment of inertia, kg m^2. Jalili & Olgac (1998), Table B: 0.2087e-2.
    I_beam_table : float
        The table's beam mass moment of inertia, kg m^2 (the paper: 0.1988e-2). Not used by the plant,
        only by ``I_rigid_nominal`` (see the module docstring).
    r0 : float
        Hub radius (beam root offset from the axis), m. Jalili & Olgac (1998), Table B: 0.065.
    substeps : int
        RK4 sub-steps per control step (>= 1).

    Attributes
    ----------
    beta_L, beta : numpy.ndarray
        Clamped-free eigenvalues ``beta_j L`` and wavenumbers ``beta_j`` (1/m).
    frequencies : numpy.ndarray
        Clamped-free natural frequencies ``w_j = beta_j^2 sqrt(E I/(rho A))``, rad/s (A7).
    b : numpy.ndarray
        Coupling coefficients ``b_j = int_0^L (r0 + x) phi_j dx`` (A8), m^(3/2).
    phi_tip : numpy.ndarray
        Mode shapes at the tip ``phi_j(L)``, m^(-1/2).
    mass_per_length : float
        ``rho A``, kg/m.
    I_total : float
        ``I_hub + rho A ((r0 + L)^3 - r0^3)/3`` (A9), kg m^2.
    I_rigid_nominal : float
        ``I_hub + I_beam_table``, the paper's rigid-body inertia, kg m^2.
    I_high_frequency : float
        ``I_total - rho A sum b_j^2``: the inertia a torque step sees before the modes respond;
        ``1/I_high_frequency`` is the linearisation's hub input gain. kg m^2.

    Notes
    -----
    The object is immutable (derived quantities are cached); build a new one to change a parameter.
    ``step``/``simulate`` raise ``ValueError`` naming ``dt`` when ``dt/substeps`` times the highest
    linear mode exceeds RK4's stability limit 2 sqrt(2) (the result would be numerical blow-up).
    Besides the outputs, ``energy`` and ``angular_momentum`` give the two balance laws
    (``E' = T theta'``, ``H' = T``) for checking runs.
    """

    def __init__(
        self,
        n_modes: int = 3,
        rho: float = 2710.0,
        E: float = 71e9,
        h: float = 2e-2,
        width: float = 8e-4,
        L: float = 0.575,
        area: float = 1.56e-5,
        area_moment: float = 8.533e-13,
        I_hub: float = 0.2087e-2,
        I_beam_table: float = 0.1988e-2,
        r0: float = 0.065,
        substeps: int = 10,
    ):
        s = object.__setattr__
        s(self, "n_modes", v.integer(n_modes, "n_modes", 1))
        s(self, "rho", v.positive(rho, "rho"))
        s(self, "E", v.positive(E, "E"))
        s(self, "h", v.positive(h, "h"))
        s(self, "width", v.positive(width, "width"))
        s(self, "L", v.positive(L, "L"))
        s(self, "area", v.positive(area, "area"))
        s(self, "area_moment", v.positive(area_moment, "area_moment"))
        s(self, "I_hub", v.positive(I_hub, "I_hub"))
        s(self, "I_beam_table", v.positive(I_beam_table, "I_beam_table"))
        s(self, "r0", v.positive(r0, "r0"))
        s(self, "substeps", v.integer(substeps, "substeps", 1))

        try:
            with np.errstate(all="ignore"):
                self._derive()
            ok = self._derived_finite()
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            used = {k: getattr(self, k) for k in ("rho", "E", "L", "area", "area_moment", "I_hub", "r0")}
            if not math.isfinite(self.I_hub + self.I_beam_table):
                used = {"I_hub": self.I_hub, "I_beam_table": self.I_beam_table}
            name = v.blame(used, {k: _DEFAULTS[k] for k in used})
            raise ValueError(f"{name}: the beam's modal data (frequencies, couplings, inertias) are not finite "
                             f"and positive for {name} = {getattr(self, name)!r} with the other parameters given")

    def _derived_finite(self) -> bool:
        """Every derived quantity finite, and those that must be positive positive."""
        arrays = (self.beta_L, self.beta, self.frequencies, self.b, self.phi_tip, self._sigma, self._p_coef,
                  self._w2)
        scalars = (self.mass_per_length, self.I_total, self.I_rigid_nominal, self.I_high_frequency, self._c0,
                   self._w_max)
        return (v.all_finite(*arrays, scalars) and self.mass_per_length > 0.0 and self.I_high_frequency > 0.0
                and self._c0 > 0.0 and bool(np.all(self.frequencies > 0.0)) and self._w_max > 0.0)

    def _derive(self) -> None:
        """Modal data and the constants of the closed-form elimination, from the parameters."""
        s = object.__setattr__
        n, L = self.n_modes, self.L
        rho_a = self.rho * self.area
        beta_l = clamped_free_eigenvalues(n)
        beta = beta_l / L
        # sigma = (cosh bL + cos bL)/(sinh bL + sin bL), numerator and denominator multiplied by
        # 2 e^-bL so that it stays finite for high modes; 1 - sigma is ~e^-bL and is formed from
        # sinh - cosh = -e^-bL rather than by cancellation.
        em = np.exp(-beta_l)
        den = 1.0 - em * em + 2.0 * np.sin(beta_l) * em
        sigma = (1.0 + em * em + 2.0 * np.cos(beta_l) * em) / den
        # (1 - sigma)/(2 e^-bL): the O(1) factor of the growing exponential in the mode shapes.
        p_coef = (np.sin(beta_l) - np.cos(beta_l) - em) / den
        # With the ODE phi'''' = beta^4 phi and the free-end conditions phi''(L) = phi'''(L) = 0:
        # int phi = -phi'''(0)/beta^4 = 2 C sigma/beta, int x phi = phi''(0)/beta^4 = 2 C/beta^2.
        c_norm = 1.0 / math.sqrt(L)  # int_0^L (cosh - cos - sigma (sinh - sin))^2 dx = L
        b = 2.0 * c_norm * (self.r0 * sigma / beta + 1.0 / beta**2)
        w = beta**2 * math.sqrt(self.E * self.area_moment / rho_a)

        i_total = self.I_hub + rho_a * ((self.r0 + L) ** 3 - self.r0**3) / 3.0
        i_hf = i_total - rho_a * float(np.dot(b, b))

        for name, arr in (("beta_L", beta_l), ("beta", beta), ("frequencies", w), ("b", b)):
            arr.setflags(write=False)
            s(self, name, arr)
        s(self, "_sigma", sigma)
        s(self, "_p_coef", p_coef)
        s(self, "_c_norm", c_norm)
        s(self, "mass_per_length", rho_a)
        s(self, "I_total", i_total)
        s(self, "I_rigid_nominal", self.I_hub + self.I_beam_table)
        s(self, "I_high_frequency", i_hf)
        tip = self.mode_shapes(L)
        tip.setflags(write=False)
        s(self, "phi_tip", tip)

        # Scaled constants of the closed-form elimination (see _advance / derivatives).
        w2 = w * w
        s(self, "_w2", w2)
        s(self, "_c0", i_hf / rho_a)  # = I_t/(rho A) - sum b^2, the state-free part of C_p (A11)
        s(self, "_w2_t", tuple(float(x) for x in w2))
        s(self, "_b_t", tuple(float(x) for x in b))
        s(self, "_bw2_t", tuple(float(x) for x in b * w2))
        wn, _ = self.linear_modes()
        s(self, "_w_max", float(wn[-1]))

    def __setattr__(self, name, value):
        raise AttributeError(f"HubBeam is immutable; build a new one to change {name!r}")

    def __repr__(self) -> str:
        return (
            f"HubBeam(n_modes={self.n_modes}, L={self.L}, r0={self.r0}, I_hub={self.I_hub}, "
            f"I_total={self.I_total:.6g}, substeps={self.substeps})"
        )

    # ------------------------------------------------------------------ geometry

    @property
    def n_states(self) -> int:
        """``2 + 2 n_modes``: ``[theta, q_1..q_n, theta', q_1'..q_n']``."""
        return 2 + 2 * self.n_modes

    def mode_shapes(self, x, derivative: int = 0) -> np.ndarray:
        """Normalised clamped-free mode shapes (or a derivative) at positions ``x`` along the beam.

        Parameters
        ----------
        x : array_like
            Positions in [0, L], m (measured from the clamp at the hub rim).
        derivative : int
            Order of the x-derivative, 0..4.

        Returns
        -------
        numpy.ndarray, shape ``np.shape(x) + (n_modes,)``
            ``d^k phi_j / dx^k`` at ``x``, in m^(-1/2 - k).
        """
        k = v.integer(derivative, "derivative", 0)
        if k > 4:
            raise ValueError(f"derivative: must be <= 4, got {k}")
        xa = np.asarray(x, dtype=np.float64)
        if not np.all(np.isfinite(xa)):
            raise ValueError("x: must be finite")
        tol = 1e-12 * self.L
        if np.any(xa < -tol) or np.any(xa > self.L + tol):
            raise ValueError(f"x: must lie in [0, L] = [0, {self.L}]")
        z = xa[..., None] * self.beta
        # cosh z - sigma sinh z = p + m and sinh z - sigma cosh z = p - m, with
        # p = (1 - sigma) e^z / 2 = p_coef e^(z - bL) and m = (1 + sigma) e^-z / 2: neither overflows
        # nor cancels for large beta_j L.
        p = self._p_coef * np.exp(z - self.beta_L)
        m = 0.5 * (1.0 + self._sigma) * np.exp(-z)
        sig = self._sigma
        c, s = np.cos(z), np.sin(z)
        if k in (0, 4):
            val = (p + m) - c + sig * s
        elif k == 1:
            val = (p - m) + s + sig * c
        elif k == 2:
            val = (p + m) + c - sig * s
        else:
            val = (p - m) - s - sig * c
        return self._c_norm * self.beta**k * val

    # ------------------------------------------------------------------ nonlinear model

    def _check_states(self, states, name: str = "states") -> np.ndarray:
        a = np.asarray(states, dtype=np.float64)
        if a.ndim < 1 or a.shape[-1] != self.n_states:
            raise ValueError(f"{name}: last axis must have length {self.n_states}, got shape {a.shape}")
        return a

    def _theta_ddot(self, states: np.ndarray, torque) -> np.ndarray:
        # Closed-form elimination of the bordered system A5/A6: substituting
        # q'' = (theta'^2 - w^2) q - b theta'' into A6 gives
        #   C_p theta'' = T/(rho A) - 2 theta' q.q' + sum b_i (w_i^2 - theta'^2) q_i,
        #   C_p = I_t/(rho A) - b.b + q.q  (the paper's A11), always >= I_hub/(rho A) > 0.
        n = self.n_modes
        q = states[..., 1 : n + 1]
        thd = states[..., n + 1]
        qd = states[..., n + 2 :]
        num = (
            np.asarray(torque, dtype=np.float64) / self.mass_per_length
            - 2.0 * thd * np.sum(q * qd, axis=-1)
            + np.sum((self.b * (self._w2 - thd[..., None] ** 2)) * q, axis=-1)
        )
        return num / (self._c0 + np.sum(q * q, axis=-1))

    def derivatives(self, state, torque) -> np.ndarray:
        """Time derivative of the state under the nonlinear model (A5, A6).

        Parameters
        ----------
        state : array_like, shape (..., n_states)
        torque : float or array_like broadcastable to ``state.shape[:-1]``
            Hub torque, N m.

        Returns
        -------
        numpy.ndarray, shape (..., n_states)
        """
        x = self._check_states(state, "state")
        tq = np.asarray(torque, dtype=np.float64)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(tq))):
            raise ValueError("state/torque: must be finite")
        n = self.n_modes
        thdd = self._theta_ddot(x, tq)
        q = x[..., 1 : n + 1]
        thd = x[..., n + 1]
        out = np.empty(np.broadcast_shapes(x.shape, thdd.shape + (self.n_states,)))
        out[..., : n + 1] = x[..., n + 1 :]
        out[..., n + 1] = thdd
        out[..., n + 2 :] = (thd[..., None] ** 2 - self._w2) * q - self.b * thdd[..., None]
        return out

    def _advance(self, y: list, tau: float, h: float, nsub: int) -> list:
        """RK4 over ``nsub`` sub-steps of length ``h`` with ``tau = T/(rho A)`` held; plain floats.

        theta is cyclic (it never enters the right-hand side), so only q, theta', q' feed the stages.
        """
        n = self.n_modes
        w2, b, bw2, c0 = self._w2_t, self._b_t, self._bw2_t, self._c0
        th = y[0]
        q = y[1 : n + 1]
        thd = y[n + 1]
        qd = y[n + 2 :]
        hh = 0.5 * h
        h6 = h / 6.0

        def acc(q, thd, qd):
            t2 = thd * thd
            a = (tau - 2.0 * thd * sum(map(mul, q, qd)) + sum(map(mul, bw2, q)) - t2 * sum(map(mul, b, q))) / (
                c0 + sum(map(mul, q, q))
            )
            return a, [(t2 - wi) * qi - bi * a for wi, qi, bi in zip(w2, q, b)]

        for _ in range(nsub):
            a1, p1 = acc(q, thd, qd)
            thd2 = thd + hh * a1
            q2 = [qi + hh * vi for qi, vi in zip(q, qd)]
            qd2 = [vi + hh * pi for vi, pi in zip(qd, p1)]
            a2, p2 = acc(q2, thd2, qd2)
            thd3 = thd + hh * a2
            q3 = [qi + hh * vi for qi, vi in zip(q, qd2)]
            qd3 = [vi + hh * pi for vi, pi in zip(qd, p2)]
            a3, p3 = acc(q3, thd3, qd3)
            thd4 = thd + h * a3
            q4 = [qi + h * vi for qi, vi in zip(q, qd3)]
            qd4 = [vi + h * pi for vi, pi in zip(qd, p3)]
            a4, p4 = acc(q4, thd4, qd4)
            th += h6 * (thd + 2.0 * (thd2 + thd3) + thd4)
            q = [qi + h6 * (v1 + 2.0 * (v2 + v3) + v4) for qi, v1, v2, v3, v4 in zip(q, qd, qd2, qd3, qd4)]
            thd += h6 * (a1 + 2.0 * (a2 + a3) + a4)
            qd = [vi + h6 * (k1 + 2.0 * (k2 + k3) + k4) for vi, k1, k2, k3, k4 in zip(qd, p1, p2, p3, p4)]
        return [th, *q, thd, *qd]

    def _substep(self, dt) -> tuple[float, float]:
        dt = v.positive(dt, "dt")
        h = dt / self.substeps
        if h * self._w_max >= _RK4_LIMIT:
            raise ValueError(
                f"dt: dt/substeps = {h:.3g} s times the highest mode {self._w_max:.4g} rad/s exceeds RK4's "
                f"stability limit {_RK4_LIMIT:.3f}; use a smaller dt or more substeps"
            )
        return dt, h

    def step(self, state, torque, dt) -> np.ndarray:
        """State after one control step ``dt`` with ``torque`` held (RK4, ``substeps`` sub-steps).

        Parameters
        ----------
        state : array_like, shape (n_states,)
        torque : float
            Hub torque, N m, constant over the step (ZOH).
        dt : float
            Control period, s.

        Returns
        -------
        numpy.ndarray, shape (n_states,)
        """
        x = v.vector(state, "state", self.n_states)
        tq = v.real(torque, "torque")
        _, h = self._substep(dt)
        return np.array(self._advance(x.tolist(), tq / self.mass_per_length, h, self.substeps))

    def simulate(self, torque, dt, x0=None) -> np.ndarray:
        """Open-loop run: ``torque[k]`` held on ``[k dt, (k + 1) dt)``.

        Parameters
        ----------
        torque : array_like, shape (N,)
            Hub torque samples, N m.
        dt : float
            Control period, s.
        x0 : array_like, shape (n_states,), optional
            Initial state (rest by default).

        Returns
        -------
        numpy.ndarray, shape (N + 1, n_states)
            States at ``t_k = k dt``, k = 0..N.
        """
        u = v.vector(torque, "torque").tolist()
        states, _ = self._integrate(lambda k, _state: u[k], len(u), dt, x0)
        return states

    def simulate_closed_loop(self, controller, n_steps, dt, x0=None) -> tuple[np.ndarray, np.ndarray]:
        """Closed-loop run with a sampled controller ``controller(k, state) -> torque``.

        At each ``t_k = k dt`` the controller sees (a copy of) the state and returns the torque
        held on ``[t_k, t_{k+1})``.

        Parameters
        ----------
        controller : callable
            ``controller(k: int, state: numpy.ndarray) -> float`` (N m).
        n_steps : int
            Number of control steps (>= 0).
        dt : float
            Control period, s.
        x0 : array_like, shape (n_states,), optional
            Initial state (rest by default).

        Returns
        -------
        states : numpy.ndarray, shape (n_steps + 1, n_states)
        torques : numpy.ndarray, shape (n_steps,)
            The torques actually applied.
        """
        if not callable(controller):
            raise TypeError(f"controller: expected a callable, got {type(controller).__name__}")
        n = v.integer(n_steps, "n_steps", 0)
        return self._integrate(lambda k, state: v.real(controller(k, state.copy()), "torque"), n, dt, x0)

    def _integrate(self, torque_at, n: int, dt, x0) -> tuple[np.ndarray, np.ndarray]:
        """The fixed-step loop shared by both runs: torque_at(k, state) is held on [k dt, (k + 1) dt)."""
        _, h = self._substep(dt)
        x = np.zeros(self.n_states) if x0 is None else v.vector(x0, "x0", self.n_states)
        states = np.empty((n + 1, self.n_states))
        torques = np.empty(n)
        states[0] = x
        y = x.tolist()
        inv_rho_a, nsub = 1.0 / self.mass_per_length, self.substeps
        for k in range(n):
            uk = torque_at(k, states[k])
            torques[k] = uk
            y = self._advance(y, uk * inv_rho_a, h, nsub)
            states[k + 1] = y
        return states, torques

    # ------------------------------------------------------------------ outputs

    def hub_angle(self, states) -> np.ndarray:
        """Hub angle theta, rad, for states of shape (..., n_states)."""
        return self._check_states(states)[..., 0]

    def hub_rate(self, states) -> np.ndarray:
        """Hub rate theta', rad/s."""
        return self._check_states(states)[..., self.n_modes + 1]

    def hub_acceleration(self, states, torques) -> np.ndarray:
        """Hub acceleration theta'' of the nonlinear model at each state under the applied torque.

        ``torques`` must broadcast against ``states.shape[:-1]``; for ``simulate`` output pass
        ``states[:-1]`` with the torque sequence (torque k acts from sample k).
        """
        x = self._check_states(states)
        tq = np.asarray(torques, dtype=np.float64)
        try:
            np.broadcast_shapes(tq.shape, x.shape[:-1])
        except ValueError:
            raise ValueError(
                f"torques: shape {tq.shape} does not broadcast against states {x.shape[:-1]}"
            ) from None
        return self._theta_ddot(x, tq)

    def tip_deflection(self, states) -> np.ndarray:
        """Transverse tip deflection ``u_y(L) = sum_j q_j phi_j(L)`` in the rotating frame, m."""
        x = self._check_states(states)
        return x[..., 1 : self.n_modes + 1] @ self.phi_tip

    def tip_rate(self, states) -> np.ndarray:
        """Transverse tip velocity relative to the rotating frame, ``sum_j q_j' phi_j(L)``, m/s."""
        x = self._check_states(states)
        return x[..., self.n_modes + 2 :] @ self.phi_tip

    def energy(self, states) -> np.ndarray:
        """Kinetic plus strain energy (A1, A2 with u_x = 0), J. ``E' = T theta'``."""
        x = self._check_states(states)
        n = self.n_modes
        q, thd, qd = x[..., 1 : n + 1], x[..., n + 1], x[..., n + 2 :]
        modal = (
            thd**2 * np.sum(q * q, axis=-1)
            + np.sum(qd * qd, axis=-1)
            + 2.0 * thd * (qd @ self.b)
            + np.sum(self._w2 * q * q, axis=-1)
        )
        return 0.5 * self.I_total * thd**2 + 0.5 * self.mass_per_length * modal

    def angular_momentum(self, states) -> np.ndarray:
        """Angular momentum about the hub axis, ``I_t theta' + rho A (theta' q.q + b.q')``, kg m^2/s.

        theta is cyclic in the Lagrangian, so this is its conjugate momentum and ``H' = T``.
        """
        x = self._check_states(states)
        n = self.n_modes
        q, thd, qd = x[..., 1 : n + 1], x[..., n + 1], x[..., n + 2 :]
        return self.I_total * thd + self.mass_per_length * (thd * np.sum(q * q, axis=-1) + qd @ self.b)

    # ------------------------------------------------------------------ linearisation

    def linearize(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time (A, B) about rest (Jalili & Olgac 1998, eq. 26), same state layout, input torque.

        Dropping the cubic terms of A5/A6: ``theta'' = (T/(rho A) + sum b_i w_i^2 q_i)/c0`` with
        ``c0 = I_high_frequency/(rho A)``, and ``q'' = -w^2 q - b theta''``.

        Returns
        -------
        A : numpy.ndarray, shape (n_states, n_states)
        B : numpy.ndarray, shape (n_states, 1)
        """
        n = self.n_modes
        a = np.zeros((self.n_states, self.n_states))
        bmat = np.zeros((self.n_states, 1))
        a[: n + 1, n + 1 :] = np.eye(n + 1)
        row = self.b * self._w2 / self._c0  # d theta'' / d q
        a[n + 1, 1 : n + 1] = row
        a[n + 2 :, 1 : n + 1] = -np.diag(self._w2) - np.outer(self.b, row)
        bmat[n + 1, 0] = 1.0 / self.I_high_frequency
        bmat[n + 2 :, 0] = -self.b / self.I_high_frequency
        return a, bmat

    def linear_modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Flexible modes of the linearised, free-hub model, sorted ascending.

        These solve ``I_t/(rho A) + sum_j b_j^2 W^2/(w_j^2 - W^2) = 0`` and interlace with the
        clamped-free frequencies, ``w_j < W_j < w_{j+1}`` (adding the hub's degree of freedom to the
        clamped beam, Rayleigh's separation theorem). They, not ``frequencies``, are what a shaper
        for this plant must be designed on. The model has no damping, so ``zeta`` is zero.

        Returns
        -------
        wn : numpy.ndarray, shape (n_modes,)
            rad/s.
        zeta : numpy.ndarray, shape (n_modes,)
        """
        n = self.n_modes
        # Symmetric pencil K - W^2 M in [theta, q] (A5/A6 linearised, divided by rho A).
        m = np.eye(n + 1)
        m[0, 0] = self.I_total / self.mass_per_length
        m[0, 1:] = self.b
        m[1:, 0] = self.b
        k = np.diag(np.concatenate(([0.0], self._w2)))
        lam = np.sort(eigh(k, m, eigvals_only=True))
        # lam[0] is the rigid-body mode (zero up to round-off).
        return np.sqrt(lam[1:]), np.zeros(n)

    def linear(self):
        """:meth:`linearize` as a continuous ``control.StateSpace``: input the torque ``T``, outputs the hub angle
        ``theta`` and the tip deflection ``sum_j q_j phi_j(L)`` (:meth:`tip_deflection`).

        Its lightly damped poles are the free-hub modes of :meth:`linear_modes` (undamped). Needs python-control
        (ImportError naming the extra ``flexctl[control]`` otherwise).
        """
        a, b = self.linearize()
        n = self.n_modes
        c = np.zeros((2, self.n_states))
        c[0, 0] = 1.0
        c[1, 1 : n + 1] = self.phi_tip
        q = [f"q{j}" for j in range(1, n + 1)]
        return state_space(a, b, c, states=["theta", *q, "theta_dot", *(f"{s}_dot" for s in q)], inputs=["T"],
                           outputs=["theta", "tip"], what="HubBeam.linear()")

    def discretize(self, dt) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH (Ad, Bd) of the linearisation at sample period dt."""
        a, b = self.linearize()
        return zoh(a, b, v.positive(dt, "dt"))
