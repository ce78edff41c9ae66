"""Three-joint, two-link arm driven by PMDC motors (Nazin, Alazki & Poznyak (2023), sec. 6, Fig. 1, eq. 25-36).

Geometry (Fig. 1 and eq. 35)
----------------------------
Joint 1 turns the arm about the vertical axis (base rotation ``phi1``), joint 2 lifts link 1 (shoulder elevation
``phi2`` above the horizontal), joint 3 bends link 2 relative to link 1 (elbow ``phi3``). The shoulder is at the
origin. With ``rho = l1 cos phi2 + l2 cos(phi2 + phi3)`` the horizontal reach, the tip is (eq. 35)::

    x = rho cos phi1,   y = rho sin phi1,   z = l1 sin phi2 + l2 sin(phi2 + phi3).

Mechanics (eq. 25)
------------------
``D(q) q'' + C(q, q') q' + G(q) + air(q') = tau + disturbance``, ``D = M(q) + W' J W`` (the rotor inertias seen
through the gears ``W``). Links: the paper gives only ``m1 = m2 = 1`` kg; the masses are taken as
**point masses at the distal end of each link** (elbow and tip). From ``T = 1/2 sum m_i |p_i'|^2`` ::

    M11 = m1 l1^2 cos^2 phi2 + m2 rho^2
    M22 = m1 l1^2 + m2 (l1^2 + l2^2 + 2 l1 l2 cos phi3),   M23 = m2 (l2^2 + l1 l2 cos phi3),   M33 = m2 l2^2
    M12 = M13 = 0

``C`` is built from the Christoffel symbols of ``D`` (``C_ij = sum_k Gamma_ijk q_k'``,
``Gamma_ijk = (dD_ij/dq_k + dD_ik/dq_j - dD_jk/dq_i) / 2``), so ``D' - 2 C`` is skew-symmetric (passivity).
Gravity ``G = dV/dq``, ``V = g (m1 l1 sin phi2 + m2 z)``. The air resistance of eq. 36 (``k_res``) is read as a
quadratic drag per joint, ``air_i = k_res |q_i'| q_i'`` (the norm bars are not legible in the paper; this reading is dissipative,
``q'.air >= 0``); the paper lists eq. 36 as its whole ``C q'`` term, here it is added to the Coriolis and centripetal
forces the Lagrangian gives. Energy balance: ``d/dt (1/2 q' D q' + V) = q'.(tau + disturbance - air)``.

Motors (eq. 25 third line, eq. 27-29)
-------------------------------------
``tau = W K_a I_a``, ``L_a I_a' + R_a I_a + K_e W q' = v_a``: the motor shafts turn at ``W q'`` (``W`` the gear
ratios), ``K_a`` are the motors' torque constants and ``K_e`` their back-EMF constants; the rotors add ``W' J W``
to the inertia. The voltage law of eq. 27-28 cancels the resistive and back-EMF drops, ``v_a = v1 + v2`` with
``v1 = R_a I_a + K_e W q'``, so that ``L_a I_a' = v2`` (eq. 29) and the torque follows ``W K_a L_a^-1 v2`` (eq. 30).
Sampled at ``dt`` with the voltage held over the step, ``v1`` is taken at the sample, and the resistive drop then
grows with the current within the step (``L_a / R_a = 2`` ms here, not long against ``dt = 1`` ms): :meth:`voltage`
chooses ``v2`` so that the held voltage brings the current exactly to ``I_ref = (W K_a)^-1 tau_cmd`` at the end of
the step (the zero-order-hold solution of the armature equation), ``v2 = R_a (I_ref - I_a) / (1 - exp(-R_a dt /
L_a))``; only the drift of the back-EMF within the step is left. For ``R_a dt / L_a -> 0`` this is
``L_a (I_ref - I_a) / dt``, eq. 29 integrated over one step.

Values (sec. 6.5): what the paper leaves ambiguous or illegible, and the reading chosen
-----------------------------------------------------------------------
As printed (no units except for ``g``, the masses and the lengths): ``W`` and ``K_a`` full symmetric 3x3 matrices,
``W = [[0.05, 0.04, 0.06], [0.04, 0.044, 0.022], [0.06, 0.022, 0.057]]``,
``K_a = [[0.02, 0.04, 0.06], [0.04, 0.08, 0.1], [0.06, 0.1, 0.04]]``, ``J = [[0.021, 0.0006, 0], [0.0006, 0.021, 0],
[0, 0, 0.0407]]``, ``L_a = 2 I``, ``K_e = diag(70, 140, 151)``; ``R_a`` not given; ``k_res = 1.1 x 10 6`` (the
exponent's minus sign lost, as in ``theta = 10 3``). Taken literally in SI units (:meth:`PmdcArm.as_printed`) this is
not a drive: ``W K_a`` has a condition number of ~2e3 and gains of ~1e-3 N m/A, so merely holding the arm at the
demo's start takes ~3e5 A; ``W`` and ``K_a`` are indefinite (a current pattern whose torque opposes it); a ``2`` H
armature needs kilovolts to change its current by amperes within a 1 ms sample; and a PMDC motor's torque and
back-EMF constants are the same number in SI units (N m/A = V s/rad), while the printed ``K_a`` (0.02-0.1) and
``K_e`` (70-151) are three orders of magnitude apart. The reading chosen (each printed number kept where the paper
shows it legibly; the units, the layout and one exponent are what is read):

* **One motor per joint** (eq. 25: "n independent PMDC motors", fully allocated control; the text defines ``J``,
  ``K_e``, ``L_a``, ``R_a`` as diagonal): ``W``, ``K_a`` and ``J`` are diagonal, their printed diagonals kept and
  the off-diagonal entries (which would couple one motor's current, or rotor, into another joint) dropped.
  ``K_a = diag(0.02, 0.08, 0.04)`` N m/A, the torque constants of small servo motors.
* **K_e in mN m/A (= mV s/rad)**, the datasheet unit of a motor constant: ``K_e = diag(0.070, 0.140, 0.151)`` V s/rad,
  the same order as ``K_a`` as a motor's two constants must be (the paper's differ by factors 1.75-3.8; kept).
* **W, the gear ratios, lost an exponent** (``x 10^3``): ``W = diag(50, 44, 57)``, which multiplies torque in eq. 25.
  With the printed 0.05 a motor would turn 20 times slower than its joint and divide its torque by 20. (The other
  reading, the printed numbers as reductions ``1:20, 1:22.7, 1:17.5``, i.e. ``W^-1`` in eq. 25, also gives a
  drive, but with peaks of ~20 A and ~45 V on the demo's task.)
* **J in kg cm^2**, the datasheet unit of rotor inertia: ``J = 1e-4 diag(0.021, 0.021, 0.0407)`` kg m^2, a 20-40
  g cm^2 rotor as on motors of these torque constants; through the gears ``W' J W = diag(5.3e-3, 4.1e-3, 1.3e-2)``
  kg m^2, a few per cent of the links'. (In kg m^2 it would be 50-130 kg m^2 and the currents kiloamperes.)
* **L_a in mH**: ``L_a = 2e-3 I`` H. ``R_a = I`` Ohm is chosen (not given); ``L_a / R_a = 2`` ms.
* ``k_res = 1.1e-6``, ``g = 9.81``, ``l1 = 0.35``, ``l2 = 0.67``, ``m1 = m2 = 1`` as printed.

Consequences (tested): the holding currents at the demo's start are 0.63 and 2.7 A (shoulder, elbow), and the
demo's peaks are tens of volts and a few amperes. The literal reading is kept as :meth:`PmdcArm.as_printed` and the
printed matrices as ``W_PAPER``, ``K_A_PAPER``, ``J_PAPER``, ``L_A_PAPER``, ``K_E_PAPER``.

The disturbance (eq. 25's ``vartheta``) is uniform in ``[-0.8, 0.8]`` per joint, N m, drawn by :meth:`disturbance`
from a seeded generator, once per control step and held over it.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _testing
from ... import _validate as v
from ...interop import state_space

W_PAPER = ((0.05, 0.04, 0.06), (0.04, 0.044, 0.022), (0.06, 0.022, 0.057))
K_A_PAPER = ((0.02, 0.04, 0.06), (0.04, 0.08, 0.1), (0.06, 0.1, 0.04))
J_PAPER = ((0.021, 0.0006, 0.0), (0.0006, 0.021, 0.0), (0.0, 0.0, 0.0407))
L_A_PAPER = (2.0, 2.0, 2.0)
K_E_PAPER = (70.0, 140.0, 151.0)
R_A_CHOSEN = (1.0, 1.0, 1.0)

#: The reading chosen (module docstring): one geared motor per joint, SI units.
W_CHOSEN = ((50.0, 0.0, 0.0), (0.0, 44.0, 0.0), (0.0, 0.0, 57.0))
K_A_CHOSEN = ((0.02, 0.0, 0.0), (0.0, 0.08, 0.0), (0.0, 0.0, 0.04))
J_CHOSEN = ((0.021e-4, 0.0, 0.0), (0.0, 0.021e-4, 0.0), (0.0, 0.0, 0.0407e-4))
L_A_CHOSEN = (2e-3, 2e-3, 2e-3)
K_E_CHOSEN = (0.070, 0.140, 0.151)

_SCALARS = dict(l1=0.35, l2=0.67, m1=1.0, m2=1.0, g=9.81, k_res=1.1e-6, disturbance_bound=0.8)


def _matrix(value, name: str) -> np.ndarray:
    a = v.real_array(value, name)
    if a.shape != (3, 3):
        raise ValueError(f"{name}: expected shape (3, 3), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite")
    return a


def _diagonal(value, name: str) -> np.ndarray:
    """Positive diagonal given as shape (3,) or as a diagonal (3, 3) matrix."""
    a = v.real_array(value, name)
    if a.shape == (3, 3):
        if np.any(a - np.diag(np.diag(a))):
            raise ValueError(f"{name}: expected a diagonal matrix")
        a = np.diag(a).copy()
    if a.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,) or a diagonal (3, 3), got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError(f"{name}: must be finite and > 0")
    return a


def _solve3(a, b) -> tuple:
    """``a^-1 b`` for a 3x3 ``a`` (Cramer's rule; ``a`` = D(q) is symmetric positive definite, well conditioned)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    b0, b1, b2 = b
    x0 = (b0 * c00 + b1 * (a02 * a21 - a01 * a22) + b2 * (a01 * a12 - a02 * a11)) / det
    x1 = (b0 * c01 + b1 * (a00 * a22 - a02 * a20) + b2 * (a02 * a10 - a00 * a12)) / det
    x2 = (b0 * c02 + b1 * (a01 * a20 - a00 * a21) + b2 * (a00 * a11 - a01 * a10)) / det
    return x0, x1, x2


class PmdcArm:
    """Three-joint arm of Nazin et al. (2023), Fig. 1, with PMDC motors; fixed-step RK4.

    State ``x = [phi1, phi2, phi3, phi1', phi2', phi3', I1, I2, I3]`` (rad, rad/s, A); input the armature voltages
    ``v_a`` (V), held over each step, and the disturbance torque (N m), held likewise.

    Parameters
    ----------
    l1, l2 : float
        Link lengths, m (paper: 0.35, 0.67).
    m1, m2 : float
        Point masses at the elbow and at the tip, kg (paper: 1, 1).
    g : float
        Gravity, m/s^2 (9.81).
    k_res : float
        Air-resistance coefficient of eq. 36 (1.1e-6), >= 0.
    W, K_a, J : array_like, shape (3, 3)
        Gear-ratio matrix (motor speeds ``W q'``), torque constants (N m/A) and rotor inertia (kg m^2) of sec. 6.5,
        in the reading of the module docstring: ``diag(50, 44, 57)``, ``diag(0.02, 0.08, 0.04)``, the printed ``J``'s
        diagonal in kg cm^2 (``J`` symmetric positive definite; ``W K_a`` invertible).
    L_a, K_e, R_a : array_like, shape (3,) (or diagonal (3, 3))
        Armature inductances (H; 2 mH), back-EMF constants (V s/rad; 0.070, 0.140, 0.151) and resistances (Ohm;
        the chosen 1 Ohm).
    disturbance_bound : float
        Half-width of the uniform disturbance, N m (0.8), >= 0.
    seed : int
        Seed of the disturbance generator (:func:`flexctl._testing.rng`).
    substeps : int
        RK4 sub-steps per :meth:`step` (>= 1).

    Raises
    ------
    ValueError, TypeError
        Naming the parameter: out of range, wrong shape, ``J`` not positive definite, ``W K_a`` singular, or a
        combination whose derived quantities are not finite.
    """

    def __init__(self, l1=0.35, l2=0.67, m1=1.0, m2=1.0, g=9.81, k_res=1.1e-6, W=W_CHOSEN, K_a=K_A_CHOSEN,
                 J=J_CHOSEN, L_a=L_A_CHOSEN, K_e=K_E_CHOSEN, R_a=R_A_CHOSEN, disturbance_bound=0.8,
                 seed=_testing.SEED, substeps=1):
        self.l1 = v.positive(l1, "l1")
        self.l2 = v.positive(l2, "l2")
        self.m1 = v.positive(m1, "m1")
        self.m2 = v.positive(m2, "m2")
        self.g = v.real(g, "g")
        self.k_res = v.real(k_res, "k_res")
        if self.k_res < 0.0:
            raise ValueError(f"k_res: must be >= 0, got {self.k_res}")
        self.disturbance_bound = v.real(disturbance_bound, "disturbance_bound")
        if self.disturbance_bound < 0.0:
            raise ValueError(f"disturbance_bound: must be >= 0, got {self.disturbance_bound}")
        self.W = _matrix(W, "W")
        self.K_a = _matrix(K_a, "K_a")
        self.J = _matrix(J, "J")
        self.L_a = _diagonal(L_a, "L_a")
        self.K_e = _diagonal(K_e, "K_e")
        self.R_a = _diagonal(R_a, "R_a")
        self.substeps = v.integer(substeps, "substeps", 1)
        if np.any(self.J != self.J.T) or np.linalg.eigvalsh(self.J)[0] <= 0.0:
            raise ValueError("J: must be symmetric positive definite")
        with np.errstate(all="ignore"):
            self.torque_matrix = self.W @ self.K_a  # tau = W K_a I_a
            ok = np.all(np.isfinite(self.torque_matrix))
            try:
                self.torque_matrix_inv = np.linalg.inv(self.torque_matrix) if ok else None
            except np.linalg.LinAlgError:
                self.torque_matrix_inv = None
        if not ok:
            name = self._blame_matrices(("W", "K_a"))
            raise ValueError(f"{name}: the torque matrix W K_a is not finite")
        if self.torque_matrix_inv is None or not np.all(np.isfinite(self.torque_matrix_inv)):
            raise ValueError("K_a: W K_a must be invertible (with W)")
        with np.errstate(all="ignore"):
            wjw = self.W.T @ self.J @ self.W
            self.rotor_inertia = 0.5 * (wjw + wjw.T)  # symmetric to the last bit
        if not np.all(np.isfinite(self.rotor_inertia)):
            name = self._blame_matrices(("W", "J"))
            raise ValueError(f"{name}: the rotor inertia W' J W is not finite")
        with np.errstate(all="ignore"):
            scal = [self.l1 * self.l1 * self.m1, self.l2 * self.l2 * self.m2, self.l1 * self.l2 * self.m2,
                    self.g * self.m1 * self.l1, self.g * self.m2 * self.l2, self.g * self.m2 * self.l1]
        if not v.all_finite(scal):
            used = {k: abs(getattr(self, k)) for k in ("l1", "l2", "m1", "m2", "g") if getattr(self, k) != 0.0}
            name = v.blame(used, {k: abs(_SCALARS[k]) for k in used})
            raise ValueError(f"{name}: the arm's inertia or gravity terms are not finite for {name} = "
                             f"{getattr(self, name)!r} with the other parameters given")
        self._wjw = tuple(tuple(float(x) for x in row) for row in self.rotor_inertia)
        self._tm = tuple(tuple(float(x) for x in row) for row in self.torque_matrix)
        self._tmi = tuple(tuple(float(x) for x in row) for row in self.torque_matrix_inv)
        self._w = tuple(tuple(float(x) for x in row) for row in self.W)
        self._ra, self._ke, self._la = (tuple(float(x) for x in a) for a in (self.R_a, self.K_e, self.L_a))
        self._gen = _testing.rng(seed)
        self.seed = seed
        self._rhs, self._inverse_dynamics = self._make_rhs()
        self._gains = (None, None)  # (dt, the voltage law's gains at dt), for the last dt used

    @classmethod
    def as_printed(cls, **kw) -> "PmdcArm":
        """The literal reading of sec. 6.5: the printed full ``W``, ``K_a``, ``J`` and ``L_a = 2`` H, ``K_e = diag(70,
        140, 151)``, all in SI units (the reading the module docstring rejects; keyword arguments override)."""
        args = dict(W=W_PAPER, K_a=K_A_PAPER, J=J_PAPER, L_a=L_A_PAPER, K_e=K_E_PAPER)
        args.update(kw)
        return cls(**args)

    def _blame_matrices(self, names) -> str:
        """The matrix to name when a product overflows: the one whose largest entry is farthest, in ratio, from
        defaults."""
        paper = {"W": W_CHOSEN, "K_a": K_A_CHOSEN, "J": J_CHOSEN}
        values = {k: float(np.max(np.abs(getattr(self, k)))) for k in names}
        return v.blame(values, {k: float(np.max(np.abs(paper[k]))) for k in names})

    # -- kinematics (eq. 35) -------------------------------------------------------------------------------
    def forward_kinematics(self, q) -> np.ndarray:
        """Tip position ``(x, y, z)`` of eq. 35, m."""
        q1, q2, q3 = (float(a) for a in q[:3])
        rho = self.l1 * math.cos(q2) + self.l2 * math.cos(q2 + q3)
        z = self.l1 * math.sin(q2) + self.l2 * math.sin(q2 + q3)
        return np.array([rho * math.cos(q1), rho * math.sin(q1), z])

    def jacobian(self, q) -> np.ndarray:
        """``dp/dq`` of eq. 35, shape (3, 3): tip velocity ``p' = J(q) q'``."""
        return np.array(self._jac_bias(q, (0.0, 0.0, 0.0))[0])

    def _jac_bias(self, q, qd):
        """(J, J' q'): the Jacobian and the velocity part of the tip acceleration, ``p'' = J q'' + J' q'``."""
        return self._tip_state(q, qd)[2:]

    def _tip_state(self, q, qd):
        """(p, p', J, J' q') on Python floats: eq. 35, its Jacobian and the velocity part of the tip acceleration."""
        q1, q2, q3 = (float(a) for a in q[:3])
        w1, w2, w3 = (float(a) for a in qd[:3])
        l1, l2 = self.l1, self.l2
        c1, s1 = math.cos(q1), math.sin(q1)
        c2, s2 = math.cos(q2), math.sin(q2)
        c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
        rho = l1 * c2 + l2 * c23
        z = l1 * s2 + l2 * s23
        r2, r3 = -z, -l2 * s23  # d rho / d phi2, d rho / d phi3
        z2, z3 = rho, l2 * c23  # dz / d phi2, dz / d phi3
        jac = ((-s1 * rho, c1 * r2, c1 * r3), (c1 * rho, s1 * r2, s1 * r3), (0.0, z2, z3))
        rhod = r2 * w2 + r3 * w3
        zd = z2 * w2 + z3 * w3
        w23 = w2 + w3
        rhodd = -zd * w2 - l2 * c23 * w23 * w3  # rho'' at q'' = 0
        zdd = rhod * w2 - l2 * s23 * w23 * w3
        bias = (-c1 * rho * w1 * w1 - 2.0 * s1 * w1 * rhod + c1 * rhodd,
                -s1 * rho * w1 * w1 + 2.0 * c1 * w1 * rhod + s1 * rhodd,
                zdd)
        p = (c1 * rho, s1 * rho, z)
        pd = (c1 * rhod - s1 * rho * w1, s1 * rhod + c1 * rho * w1, zd)
        return p, pd, jac, bias

    def jacobian_bias(self, q, qd) -> np.ndarray:
        """``J'(q, q') q'``, the tip acceleration at ``q'' = 0``, m/s^2."""
        return np.array(self._jac_bias(q, qd)[1])

    def tip(self, x):
        """Tip position and velocity ``(p, p')`` of a state."""
        x = np.asarray(x, dtype=float)
        jac = np.array(self._jac_bias(x[:3], (0.0, 0.0, 0.0))[0])
        return self.forward_kinematics(x[:3]), jac @ x[3:6]

    def inverse_kinematics(self, p, elbow: str = "up") -> np.ndarray:
        """Joint angles with tip ``p`` (eq. 35 inverted), ``phi1 = atan2(y, x)`` (reach ``rho > 0``); ``elbow="up"``
        takes ``phi3 < 0`` (the elbow above the shoulder-tip line), ``"down"`` ``phi3 > 0``.

        Raises ValueError naming ``p`` when the point is out of reach or on the base axis.
        """
        x, y, z = (float(a) for a in v.vector(p, "p", 3))
        if elbow not in ("up", "down"):
            raise ValueError(f"elbow: expected 'up' or 'down', got {elbow!r}")
        rho = math.hypot(x, y)
        if rho == 0.0:
            raise ValueError("p: on the base axis, phi1 is undetermined")
        l1, l2 = self.l1, self.l2
        c3 = (rho * rho + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        if not -1.0 <= c3 <= 1.0:
            raise ValueError(f"p: out of reach (distance {math.hypot(rho, z):.4g} m from the shoulder, "
                             f"reach [{abs(l1 - l2):.4g}, {l1 + l2:.4g}] m)")
        q3 = math.acos(c3) * (-1.0 if elbow == "up" else 1.0)
        q2 = math.atan2(z, rho) - math.atan2(l2 * math.sin(q3), l1 + l2 * math.cos(q3))
        return np.array([math.atan2(y, x), q2, q3])

    # -- dynamics (eq. 25) ---------------------------------------------------------------------------------
    def _inertia_and_partials(self, q):
        """``D(q)`` and ``dD/dphi2``, ``dD/dphi3`` (``dD/dphi1 = 0``), as tuples."""
        _, q2, q3 = (float(a) for a in q[:3])
        l1, l2, m1, m2 = self.l1, self.l2, self.m1, self.m2
        c2, s2 = math.cos(q2), math.sin(q2)
        c3, s3 = math.cos(q3), math.sin(q3)
        c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
        rho = l1 * c2 + l2 * c23
        m11 = m1 * l1 * l1 * c2 * c2 + m2 * rho * rho
        m22 = m1 * l1 * l1 + m2 * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c3)
        m23 = m2 * (l2 * l2 + l1 * l2 * c3)
        m33 = m2 * l2 * l2
        r = self._wjw
        d = ((m11 + r[0][0], r[0][1], r[0][2]),
             (r[1][0], m22 + r[1][1], m23 + r[1][2]),
             (r[2][0], m23 + r[2][1], m33 + r[2][2]))
        d11_2 = -2.0 * m1 * l1 * l1 * c2 * s2 - 2.0 * m2 * rho * (l1 * s2 + l2 * s23)
        d11_3 = -2.0 * m2 * rho * l2 * s23
        d22_3 = -2.0 * m2 * l1 * l2 * s3
        d23_3 = -m2 * l1 * l2 * s3
        dd2 = ((d11_2, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        dd3 = ((d11_3, 0.0, 0.0), (0.0, d22_3, d23_3), (0.0, d23_3, 0.0))
        return d, dd2, dd3

    def inertia(self, q) -> np.ndarray:
        """``D(q) = M(q) + W' J W``, kg m^2 (symmetric positive definite)."""
        return np.array(self._inertia_and_partials(q)[0])

    def inertia_partials(self, q) -> np.ndarray:
        """``dD/dphi_k``, shape (3, 3, 3) indexed ``[k, i, j]``."""
        _, dd2, dd3 = self._inertia_and_partials(q)
        return np.array([np.zeros((3, 3)), dd2, dd3])

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """``C(q, q')`` from the Christoffel symbols of ``D`` (``D' - 2 C`` skew-symmetric)."""
        dd = self.inertia_partials(q)  # [k, i, j]
        qd = np.asarray(qd, dtype=float)[:3]
        gamma = 0.5 * (dd.transpose(1, 2, 0) + dd.transpose(1, 0, 2) - dd)  # [i, j, k]
        return gamma @ qd

    @staticmethod
    def _coriolis_vector(qd, dd2, dd3):
        """``C(q, q') q' = D'(q, q') q' - 1/2 grad_q (q' D q')``, with the partials of
        :meth:`_inertia_and_partials` (only ``dD11/dphi2``, ``dD11/dphi3``, ``dD22/dphi3``, ``dD23/dphi3`` are
        non-zero; the tests compare with the Christoffel matrix of :meth:`coriolis_matrix`)."""
        w1, w2, w3 = float(qd[0]), float(qd[1]), float(qd[2])
        a2, a3, b3, e3 = dd2[0][0], dd3[0][0], dd3[1][1], dd3[1][2]
        w11 = w1 * w1
        return ((a2 * w2 + a3 * w3) * w1,
                b3 * w3 * w2 + e3 * w3 * w3 - 0.5 * a2 * w11,
                e3 * w3 * w2 - 0.5 * (a3 * w11 + b3 * w2 * w2 + 2.0 * e3 * w2 * w3))

    def coriolis(self, q, qd) -> np.ndarray:
        """``C(q, q') q'`` (Coriolis and centripetal torques), N m."""
        _, dd2, dd3 = self._inertia_and_partials(q)
        return np.array(self._coriolis_vector(qd, dd2, dd3))

    def gravity(self, q) -> np.ndarray:
        """``G(q) = dV/dq`` with ``V = g (m1 l1 sin phi2 + m2 z)``, N m."""
        _, q2, q3 = (float(a) for a in q[:3])
        gm2l2c23 = self.g * self.m2 * self.l2 * math.cos(q2 + q3)
        return np.array([0.0, self.g * (self.m1 + self.m2) * self.l1 * math.cos(q2) + gm2l2c23, gm2l2c23])

    def potential(self, q) -> float:
        _, q2, q3 = (float(a) for a in q[:3])
        return self.g * ((self.m1 + self.m2) * self.l1 * math.sin(q2) + self.m2 * self.l2 * math.sin(q2 + q3))

    def air_resistance(self, qd) -> np.ndarray:
        """Eq. 36 read as ``k_res |q_i'| q_i'`` (see the module docstring), N m."""
        qd = np.asarray(qd, dtype=float)[:3]
        return self.k_res * np.abs(qd) * qd

    def energy(self, x) -> float:
        """Mechanical energy ``1/2 q' D q' + V(q)``, J."""
        x = np.asarray(x, dtype=float)
        qd = x[3:6]
        return float(0.5 * qd @ self.inertia(x[:3]) @ qd + self.potential(x[:3]))

    def torque(self, x) -> np.ndarray:
        """Motor torque ``W K_a I_a`` of a state, N m."""
        return self.torque_matrix @ np.asarray(x, dtype=float)[6:9]

    def derivatives(self, x, v_a, disturbance=(0.0, 0.0, 0.0)) -> np.ndarray:
        """``x'`` of eq. 25: ``q'' = D^-1 (W K_a I_a + disturbance - C q' - G - air)``,
        ``I_a' = L_a^-1 (v_a - R_a I_a - K_e W q')``."""
        x = [float(a) for a in np.asarray(x, dtype=float)]
        va = [float(a) for a in np.asarray(v_a, dtype=float)]
        dist = [float(a) for a in np.asarray(disturbance, dtype=float)]
        return np.array(self._rates(x, va, dist))

    def _rates(self, x, va, dist) -> list:
        """:meth:`derivatives` on Python floats."""
        return [x[3], x[4], x[5], *self._rhs(x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], va, dist)]

    def _make_rhs(self):
        """Eq. 25 on Python floats with every constant bound as a closure variable (the RK4 inner loop and the
        demo's inner control loop): the right-hand side ``(q'', I_a')`` from ``(phi2, phi3, q', I_a)`` (``phi1`` does
        not enter) and the inverse dynamics ``D q'' + C q' + G``. The tests check them against :meth:`inertia`,
        :meth:`coriolis_matrix`, :meth:`gravity` and :meth:`air_resistance`."""
        cos, sin = math.cos, math.sin
        l1, l2, m2, g, kr = self.l1, self.l2, self.m2, self.g, self.k_res
        m1l1l1, m2l2l2, m2l1l2 = self.m1 * l1 * l1, m2 * l2 * l2, m2 * l1 * l2
        d11c = m1l1l1 + m2 * (l1 * l1 + l2 * l2)
        g1c, g2c = g * (self.m1 + m2) * l1, g * m2 * l2
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self._wjw
        (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = self._tm
        (n00, n01, n02), (n10, n11, n12), (n20, n21, n22) = self._w
        ra0, ra1, ra2 = self._ra
        ke0, ke1, ke2 = self._ke
        li0, li1, li2 = (1.0 / a for a in self._la)

        def terms(q2, q3, w1, w2, w3):
            """The entries of ``D`` (``d01, d02, d10, d20`` are the constant rotor terms) and ``C q' + G``."""
            c2, s2, c3, s3 = cos(q2), sin(q2), cos(q3), sin(q3)
            c23, s23 = cos(q2 + q3), sin(q2 + q3)
            rho = l1 * c2 + l2 * c23
            m23 = m2l2l2 + m2l1l2 * c3
            # C q' = D' q' - grad(q' D q')/2 with the only non-zero partials of D (see _inertia_and_partials)
            a2 = -2.0 * m1l1l1 * c2 * s2 - 2.0 * m2 * rho * (l1 * s2 + l2 * s23)  # dD11/dphi2
            a3 = -2.0 * m2 * rho * l2 * s23  # dD11/dphi3
            e3 = -m2l1l2 * s3  # dD23/dphi3 (dD22/dphi3 = 2 e3)
            w11 = w1 * w1
            gc = g2c * c23
            return (m1l1l1 * c2 * c2 + m2 * rho * rho + r00, d11c + 2.0 * m2l1l2 * c3 + r11, m23 + r12, m23 + r21,
                    m2l2l2 + r22,
                    (a2 * w2 + a3 * w3) * w1,
                    2.0 * e3 * w3 * w2 + e3 * w3 * w3 - 0.5 * a2 * w11 + g1c * c2 + gc,
                    e3 * w3 * w2 - 0.5 * (a3 * w11 + 2.0 * e3 * w2 * w2 + 2.0 * e3 * w2 * w3) + gc)

        def rhs(q2, q3, w1, w2, w3, i1, i2, i3, va, dist):
            d00, d11, d12, d21, d22, k0, k1, k2 = terms(q2, q3, w1, w2, w3)
            b0 = t00 * i1 + t01 * i2 + t02 * i3 + dist[0] - k0 - kr * abs(w1) * w1
            b1 = t10 * i1 + t11 * i2 + t12 * i3 + dist[1] - k1 - kr * abs(w2) * w2
            b2 = t20 * i1 + t21 * i2 + t22 * i3 + dist[2] - k2 - kr * abs(w3) * w3
            # q'' = D^-1 b by the adjugate (D is positive definite and well conditioned)
            c00 = d11 * d22 - d12 * d21
            c01 = d12 * r20 - r10 * d22
            c02 = r10 * d21 - d11 * r20
            det = d00 * c00 + r01 * c01 + r02 * c02
            return ((b0 * c00 + b1 * (r02 * d21 - r01 * d22) + b2 * (r01 * d12 - r02 * d11)) / det,
                    (b0 * c01 + b1 * (d00 * d22 - r02 * r20) + b2 * (r02 * r10 - d00 * d12)) / det,
                    (b0 * c02 + b1 * (r01 * r20 - d00 * d21) + b2 * (d00 * d11 - r01 * r10)) / det,
                    (va[0] - ra0 * i1 - ke0 * (n00 * w1 + n01 * w2 + n02 * w3)) * li0,
                    (va[1] - ra1 * i2 - ke1 * (n10 * w1 + n11 * w2 + n12 * w3)) * li1,
                    (va[2] - ra2 * i3 - ke2 * (n20 * w1 + n21 * w2 + n22 * w3)) * li2)

        def inverse_dynamics(q2, q3, w1, w2, w3, x0, x1, x2):
            """``D q'' + C q' + G`` at ``q'' = (x0, x1, x2)``."""
            d00, d11, d12, d21, d22, k0, k1, k2 = terms(q2, q3, w1, w2, w3)
            return (d00 * x0 + r01 * x1 + r02 * x2 + k0, r10 * x0 + d11 * x1 + d12 * x2 + k1,
                    r20 * x0 + d21 * x1 + d22 * x2 + k2)

        return rhs, inverse_dynamics

    def step(self, x, v_a, dt: float, disturbance=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Advance by ``dt`` with ``v_a`` and the disturbance held (``substeps`` classical RK4 steps).

        Raises ValueError naming ``dt`` (or ``v_a``) when the result is not finite.
        """
        dt = v.positive(dt, "dt")
        x = np.asarray(x, dtype=float)
        va = np.asarray(v_a, dtype=float)
        if not np.all(np.isfinite(va)):
            raise ValueError("v_a: must be finite")
        x = np.array(self._advance([float(a) for a in x], [float(a) for a in va],
                                   [float(a) for a in np.asarray(disturbance, dtype=float)], dt))
        if not np.all(np.isfinite(x)):
            raise ValueError(f"dt: the step is not finite (dt = {dt!r}, |v_a| up to {np.max(np.abs(va)):.3g} V)")
        return x

    def _advance(self, xs, vs, ds, dt) -> list:
        """:meth:`step` on Python floats, without the checks (NaN where it overflows): classical RK4, unrolled."""
        h = dt / self.substeps
        hh, h6 = 0.5 * h, h / 6.0
        f = self._rhs
        q1, q2, q3, w1, w2, w3, i1, i2, i3 = xs
        try:
            for _ in range(self.substeps):
                a1, a2, a3, a4, a5, a6 = f(q2, q3, w1, w2, w3, i1, i2, i3, vs, ds)
                u1, u2, u3 = w1 + hh * a1, w2 + hh * a2, w3 + hh * a3
                b1, b2, b3, b4, b5, b6 = f(q2 + hh * w2, q3 + hh * w3, u1, u2, u3,
                                           i1 + hh * a4, i2 + hh * a5, i3 + hh * a6, vs, ds)
                v1, v2, v3 = w1 + hh * b1, w2 + hh * b2, w3 + hh * b3
                c1, c2, c3, c4, c5, c6 = f(q2 + hh * u2, q3 + hh * u3, v1, v2, v3,
                                           i1 + hh * b4, i2 + hh * b5, i3 + hh * b6, vs, ds)
                z1, z2, z3 = w1 + h * c1, w2 + h * c2, w3 + h * c3
                d1, d2, d3, d4, d5, d6 = f(q2 + h * v2, q3 + h * v3, z1, z2, z3,
                                           i1 + h * c4, i2 + h * c5, i3 + h * c6, vs, ds)
                q1 += h6 * (w1 + 2.0 * u1 + 2.0 * v1 + z1)
                q2 += h6 * (w2 + 2.0 * u2 + 2.0 * v2 + z2)
                q3 += h6 * (w3 + 2.0 * u3 + 2.0 * v3 + z3)
                w1 += h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
                w2 += h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
                w3 += h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
                i1 += h6 * (a4 + 2.0 * b4 + 2.0 * c4 + d4)
                i2 += h6 * (a5 + 2.0 * b5 + 2.0 * c5 + d5)
                i3 += h6 * (a6 + 2.0 * b6 + 2.0 * c6 + d6)
        except (OverflowError, ZeroDivisionError, ValueError):
            return [math.nan] * 9
        return [q1, q2, q3, w1, w2, w3, i1, i2, i3]

    # -- the drive (eq. 27-29) and the disturbance -------------------------------------------------------
    def voltage(self, x, tau_cmd, dt: float) -> np.ndarray:
        """Armature voltages, held over a step of ``dt``, realising the torque ``tau_cmd`` at its end (eq. 27-29).

        ``v_a = R_a I_a + K_e W q'`` (eq. 28, cancels the resistive and back-EMF drops at the sample)
        ``+ R_a (I_ref - I_a) / (1 - exp(-R_a dt / L_a))`` (eq. 29 under the held voltage: the current reaches
        ``I_ref = (W K_a)^-1 tau_cmd`` at the end of the step, up to the back-EMF's drift within it).
        """
        dt = v.positive(dt, "dt")
        xs = [float(a) for a in np.asarray(x, dtype=float)]
        return np.array(self._voltage(xs, [float(a) for a in np.asarray(tau_cmd, dtype=float)], dt))

    def task_space_torque(self, x, u) -> np.ndarray:
        """Computed torque for a commanded tip acceleration ``u`` (m/s^2):
        ``tau = D J^-1 (u - J' q') + C q' + G`` (the model-based inner loop; eq. 31 writes the plant with the
        same ``D^-1``). Without disturbance and air drag it gives ``p'' = u`` exactly. Raises ValueError naming
        ``x`` at a kinematic singularity (``J`` singular)."""
        xs = [float(a) for a in np.asarray(x, dtype=float)]
        us = [float(a) for a in np.asarray(u, dtype=float)]
        return np.array(self._task_space_torque(xs, us))

    def _task_space_torque(self, xs, us, jac_bias=None) -> tuple:
        """:meth:`task_space_torque` on Python floats (``jac_bias``: ``(J, J' q')`` if already computed)."""
        q, qd = xs[0:3], xs[3:6]
        jac, bias = self._jac_bias(q, qd) if jac_bias is None else jac_bias
        try:
            qdd = _solve3(jac, (us[0] - bias[0], us[1] - bias[1], us[2] - bias[2]))
        except ZeroDivisionError:
            raise ValueError("x: the Jacobian is singular at this configuration") from None
        return self._inverse_dynamics(q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2])

    def _voltage(self, xs, tau, dt) -> list:
        """:meth:`voltage` on Python floats."""
        ti = self._tmi
        w, ra, ke = self._w, self._ra, self._ke
        if self._gains[0] != dt:
            self._gains = (dt, tuple(self._gain(r, l, dt) for r, l in zip(ra, self._la)))
        gain = self._gains[1]
        w1, w2, w3 = xs[3], xs[4], xs[5]
        t1, t2, t3 = tau[0], tau[1], tau[2]
        out = []
        for i in range(3):
            cur = xs[6 + i]
            wi, ti_ = w[i], ti[i]
            out.append(ra[i] * cur + ke[i] * (wi[0] * w1 + wi[1] * w2 + wi[2] * w3)
                       + gain[i] * (ti_[0] * t1 + ti_[1] * t2 + ti_[2] * t3 - cur))
        return out

    @staticmethod
    def _gain(r: float, l: float, dt: float) -> float:
        """``R / (1 - exp(-R dt / L))``: the held ``v2`` per ampere of current change over ``dt``."""
        decay = -math.expm1(-r * dt / l)
        return r / decay if decay > 0.0 else l / dt  # -> L / dt as R dt / L -> 0

    def linear(self, q=(0.0, 0.0, 0.0)):
        """Eq. 25 linearised about rest at the joint angles ``q``, as a continuous ``control.StateSpace``.

        The operating point is the equilibrium ``x0 = (q, 0, I_hold)`` with the :meth:`holding_current` and the
        voltages ``v0 = R_a I_hold``; the system maps deviations of ``v_a`` from ``v0`` to deviations of the state,
        outputs the joint angles. At rest the Coriolis, centripetal and air-drag terms are quadratic in ``q'``
        (no first-order part) and the motor torque balances gravity, so with ``D = D(q)``::

            dq'' = D^-1 (W K_a dI_a - dG/dq dq),     dI_a' = L_a^-1 (dv_a - R_a dI_a - K_e W dq').

        Needs python-control (ImportError naming the extra ``flexctl[control]`` otherwise).
        """
        q = v.vector(q, "q", 3)
        if not np.all(np.isfinite(q)):
            raise ValueError("q: must be finite")
        _, q2, q3 = (float(x) for x in q)
        gm2l2s23 = self.g * self.m2 * self.l2 * math.sin(q2 + q3)
        dg = np.array([[0.0, 0.0, 0.0],
                       [0.0, -self.g * (self.m1 + self.m2) * self.l1 * math.sin(q2) - gm2l2s23, -gm2l2s23],
                       [0.0, -gm2l2s23, -gm2l2s23]])
        d_inv = np.linalg.inv(self.inertia(q))
        l_inv = np.diag(1.0 / self.L_a)
        a = np.zeros((9, 9))
        a[0:3, 3:6] = np.eye(3)
        a[3:6, 0:3] = -d_inv @ dg
        a[3:6, 6:9] = d_inv @ self.torque_matrix
        a[6:9, 3:6] = -l_inv @ np.diag(self.K_e) @ self.W
        a[6:9, 6:9] = -l_inv @ np.diag(self.R_a)
        b = np.zeros((9, 3))
        b[6:9] = l_inv
        c = np.zeros((3, 9))
        c[:, 0:3] = np.eye(3)
        return state_space(a, b, c, states=["phi1", "phi2", "phi3", "phi1_dot", "phi2_dot", "phi3_dot", "I1", "I2",
                                            "I3"], inputs=["v1", "v2", "v3"], outputs=["phi1", "phi2", "phi3"],
                           what="PmdcArm.linear()")

    def holding_current(self, q) -> np.ndarray:
        """Armature currents whose torque balances gravity at rest in ``q``, A."""
        return self.torque_matrix_inv @ self.gravity(q)

    def disturbance(self, steps: int | None = None) -> np.ndarray:
        """Disturbance torques, uniform in ``[-disturbance_bound, disturbance_bound]`` per joint: one draw, shape (3,),
        or ``steps`` draws, shape (steps, 3) (the same numbers as ``steps`` single draws)."""
        b = self.disturbance_bound
        if steps is None:
            return self._gen.uniform(-b, b, 3)
        return self._gen.uniform(-b, b, (v.integer(steps, "steps", 0), 3))
