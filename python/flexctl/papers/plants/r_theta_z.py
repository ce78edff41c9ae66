"""Three-axis R-theta-Z direct-drive cylindrical robot (the sliding-mode repetitive learning paper's Fig. 1,
ASME J. Dyn. Syst. Meas. Control 122, 2000, sec. 3; dynamics as in its discretised laws, eq. 37-39).

Joints ``q = (theta, R, Z)``: theta, the rotation of the base by an NSK Megatorque direct-drive motor
(torque, N m); R, the radial translation of the slider by an NSK Megathrust linear motor (force, N); Z, the
vertical translation by a DC servo motor in torque mode through a ball screw (modelled as the force it gives
at the nut, N, with the screw's reflected rotor inertia lumped into ``M4``). Equations of motion, as the
paper's computed-torque terms of eq. 37-39 show them::

    (I1 + I2 + (M3 + M4) R^2) theta'' + 2 (M3 + M4) R R' theta' + b_theta theta' + F_theta sg(theta') = tau
    (M3 + M4) R''                     - (M3 + M4) R theta'^2   + b_R R'         + F_R sg(R')          = f_R
    M4 Z''                            + M4 g                   + b_Z Z'         + F_Z sg(Z')          = f_Z

``I1 + I2`` is the rotor of the torque motor plus the base link turning with it, ``M3`` what the R axis
carries besides the Z carriage, ``M4`` the Z carriage. The inertia matrix is diagonal and the centripetal and
Coriolis terms are the Christoffel terms of the kinetic energy
``T = (I1 + I2 + (M3 + M4) R^2) theta'^2 / 2 + (M3 + M4) R'^2 / 2 + M4 Z'^2 / 2``, so
``d/dt (T + M4 g Z) = tau theta' + f_R R' + f_Z Z' - friction power`` (passivity; tested).

Coulomb friction is smoothed for the fixed-step integration: ``sg(v) = tanh(v / v_c)`` with
``v_c = coulomb_velocity`` (2e-3 rad/s or m/s by default), the same function in the forward model and in
:meth:`RThetaZRobot.inverse_dynamics`.

Parameters (the paper gives none; plausible values for an NSK direct-drive arm, stated)
-----------------------------------------------------------------------------------------
* ``I1 + I2 = 0.06 + 0.20 kg m^2``: a Megatorque rotor (NSK RS/YS class, ~0.02-0.1 kg m^2) and the base link
  with the R-axis guide turning with it.
* ``M3 = 4.0 kg`` (Megathrust slider and strut), ``M4 = 2.5 kg`` (Z carriage, ball screw nut, electrothrust
  motor's reflected inertia and the tool).
* Viscous ``b = (0.8 N m s/rad, 10 N s/m, 30 N s/m)`` (the ball screw is the most viscous), Coulomb
  ``F = (0.5 N m, 3 N, 5 N)``, gravity ``g = 9.81 m/s^2`` on Z only (Z vertical).

Integration: classical fixed-step RK4 (default ``dt = 1 ms``, the control period), the input held over the
step (zero-order hold). Every method takes a leading batch dimension: states ``(..., 6)`` =
``(theta, R, Z, theta', R', Z')``, inputs ``(..., 3)``.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _validate as v
from ...interop import state_space

#: Defaults of the stated parameters (see the module docstring).
DEFAULTS = dict(I1=0.06, I2=0.20, M3=4.0, M4=2.5, b_theta=0.8, b_R=10.0, b_Z=30.0, F_theta=0.5, F_R=3.0,
                F_Z=5.0, coulomb_velocity=2e-3, g=9.81, dt=1e-3)


class RThetaZRobot:
    """The cylindrical direct-drive robot of eq. 37-39 (masses and friction stated, see the module docstring).

    Parameters
    ----------
    I1, I2 : float
        Torque-motor rotor and base-link inertia about the theta axis, kg m^2 (> 0 together; each >= 0).
    M3, M4 : float
        Mass carried by R besides the Z carriage, and the Z carriage, kg (> 0).
    b_theta, b_R, b_Z : float
        Viscous friction, N m s/rad and N s/m (>= 0).
    F_theta, F_R, F_Z : float
        Coulomb friction levels, N m and N (>= 0).
    coulomb_velocity : float
        Smoothing velocity ``v_c`` of ``tanh(v / v_c)`` (> 0).
    g : float
        Gravity on Z, m/s^2 (finite).
    dt : float
        RK4 step, s (> 0).

    Raises
    ------
    ValueError
        A parameter out of range, or a combination whose derived quantities (inertias, ``M4 g``, the
        friction slope ``F / v_c`` per unit inertia, the RK4 step's stiffness) are not finite, naming it.
    """

    def __init__(self, I1=DEFAULTS["I1"], I2=DEFAULTS["I2"], M3=DEFAULTS["M3"], M4=DEFAULTS["M4"],
                 b_theta=DEFAULTS["b_theta"], b_R=DEFAULTS["b_R"], b_Z=DEFAULTS["b_Z"],
                 F_theta=DEFAULTS["F_theta"], F_R=DEFAULTS["F_R"], F_Z=DEFAULTS["F_Z"],
                 coulomb_velocity=DEFAULTS["coulomb_velocity"], g=DEFAULTS["g"], dt=DEFAULTS["dt"]):
        vals = {}
        for name, val in (("I1", I1), ("I2", I2), ("b_theta", b_theta), ("b_R", b_R), ("b_Z", b_Z),
                          ("F_theta", F_theta), ("F_R", F_R), ("F_Z", F_Z)):
            x = v.real(val, name)
            if x < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {x}")
            vals[name] = x
        for name, val in (("M3", M3), ("M4", M4), ("coulomb_velocity", coulomb_velocity), ("dt", dt)):
            vals[name] = v.positive(val, name)
        vals["g"] = v.real(g, "g")
        if not vals["I1"] + vals["I2"] > 0.0:
            raise ValueError("I1: I1 + I2 must be > 0")
        self.__dict__.update(vals)
        self._derive()

    def _derive(self) -> None:
        with np.errstate(all="ignore"):
            i0 = self.I1 + self.I2
            mr = self.M3 + self.M4
            checks = {
                "I1": (i0, 1.0 / i0),
                "M3": (mr, 1.0 / mr, 2.0 * mr),
                "M4": (1.0 / self.M4,),
                v.blame({"M4": self.M4, "g": abs(self.g) or 1.0}, {"M4": DEFAULTS["M4"], "g": DEFAULTS["g"]}):
                    (self.M4 * self.g,),
                "b_theta": (self.b_theta / i0 * self.dt,),
                "b_R": (self.b_R / mr * self.dt,),
                "b_Z": (self.b_Z / self.M4 * self.dt,),
                "F_theta": (self.F_theta / self.coulomb_velocity / i0 * self.dt,),
                "F_R": (self.F_R / self.coulomb_velocity / mr * self.dt,),
                "F_Z": (self.F_Z / self.coulomb_velocity / self.M4 * self.dt,),
                "coulomb_velocity": (1.0 / self.coulomb_velocity,),
                "dt": (self.dt * 1.0,),
            }
        for name, qs in checks.items():
            if not all(math.isfinite(q) for q in qs):
                raise ValueError(f"{name}: the robot's derived quantities (inertias, M4 g, friction slopes per "
                                 f"unit inertia times dt) are not finite for {name} = {getattr(self, name)!r}")
        self._i0, self._mr = i0, mr
        self._b = np.array([self.b_theta, self.b_R, self.b_Z])
        self._F = np.array([self.F_theta, self.F_R, self.F_Z])
        self._inv_vc = 1.0 / self.coulomb_velocity
        self._acc = self._make_acc()

    def _make_acc(self):
        """Eq. 37-39 solved for the accelerations (only R and the rates enter), on floats or on arrays of one
        shape (``tanh`` from math or numpy): the one implementation of the forward model that
        :meth:`derivative`, :meth:`step` and :meth:`step_floats` share. A closure over the parameters, so a
        closed loop in Python does not pay an attribute lookup per term."""
        mr, ivc, i0 = self._mr, self._inv_vc, self._i0
        b_th, b_r, b_z = self.b_theta, self.b_R, self.b_Z
        f_th, f_r, f_z = self.F_theta, self.F_R, self.F_Z
        m4, m4g = self.M4, self.M4 * self.g

        def acc(r, thd, rd, zd, u, tanh):
            mrr = mr * r
            a_th = (u[0] - 2.0 * mrr * rd * thd - b_th * thd - f_th * tanh(thd * ivc)) / (i0 + mrr * r)
            a_r = (u[1] + mrr * thd * thd - b_r * rd - f_r * tanh(rd * ivc)) / mr
            a_z = (u[2] - m4g - b_z * zd - f_z * tanh(zd * ivc)) / m4
            return a_th, a_r, a_z

        return acc

    def __setattr__(self, name, value):
        if name in DEFAULTS:  # the derived constants (and the closure of eq. 37-39) would go stale
            raise AttributeError(f"{name}: RThetaZRobot's parameters are fixed at construction; make a new one")
        super().__setattr__(name, value)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={getattr(self, k)!r}" for k in DEFAULTS)
        return f"RThetaZRobot({inner})"

    # -- model ---------------------------------------------------------------------------------------------
    def mass_matrix_diagonal(self, q) -> np.ndarray:
        """The diagonal of M(q): ``(I1 + I2 + (M3 + M4) R^2, M3 + M4, M4)``, shape (..., 3)."""
        q = np.asarray(q, dtype=float)
        r = q[..., 1]
        out = np.empty(q.shape)
        out[..., 0] = self._i0 + self._mr * r * r
        out[..., 1] = self._mr
        out[..., 2] = self.M4
        return out

    def friction(self, qd) -> np.ndarray:
        """Viscous plus smoothed Coulomb friction ``b v + F tanh(v / v_c)``, shape (..., 3)."""
        qd = np.asarray(qd, dtype=float)
        return self._b * qd + self._F * np.tanh(qd * self._inv_vc)

    def bias(self, q, qd) -> np.ndarray:
        """Centripetal, Coriolis, gravity and friction terms h(q, q') with ``M q'' + h = u``, shape (..., 3)."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        r, thd, rd = q[..., 1], qd[..., 0], qd[..., 1]
        h = self.friction(qd)
        h[..., 0] += 2.0 * self._mr * r * rd * thd
        h[..., 1] -= self._mr * r * thd * thd
        h[..., 2] += self.M4 * self.g
        return h

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """The input that produces ``qdd`` at ``(q, qd)``: ``w_d = M(q) qdd + h(q, qd)``, shape (..., 3).

        For a reference ``q_d(t)`` this is the torque/force the learned feedforward should approach.
        """
        return self.mass_matrix_diagonal(q) * np.asarray(qdd, dtype=float) + self.bias(q, qd)

    def _rk4(self, x, u, tanh):
        """Classical RK4 over one step with ``u`` held; the positions' rates are the velocities."""
        h = self.dt
        hh, h6 = 0.5 * h, h / 6.0
        th, r, z, w1, v1, c1 = x
        a1, b1, d1 = self._acc(r, w1, v1, c1, u, tanh)
        w2, v2, c2 = w1 + hh * a1, v1 + hh * b1, c1 + hh * d1
        a2, b2, d2 = self._acc(r + hh * v1, w2, v2, c2, u, tanh)
        w3, v3, c3 = w1 + hh * a2, v1 + hh * b2, c1 + hh * d2
        a3, b3, d3 = self._acc(r + hh * v2, w3, v3, c3, u, tanh)
        w4, v4, c4 = w1 + h * a3, v1 + h * b3, c1 + h * d3
        a4, b4, d4 = self._acc(r + h * v3, w4, v4, c4, u, tanh)
        return [th + h6 * (w1 + 2.0 * (w2 + w3) + w4), r + h6 * (v1 + 2.0 * (v2 + v3) + v4),
                z + h6 * (c1 + 2.0 * (c2 + c3) + c4), w1 + h6 * (a1 + 2.0 * (a2 + a3) + a4),
                v1 + h6 * (b1 + 2.0 * (b2 + b3) + b4), c1 + h6 * (d1 + 2.0 * (d2 + d3) + d4)]

    def derivative(self, x, u) -> np.ndarray:
        """``x' = (q', M^-1 (u - h))`` for states (..., 6) and inputs (..., 3)."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        acc = self._acc(x[..., 1], x[..., 3], x[..., 4], x[..., 5], [u[..., i] for i in range(3)], np.tanh)
        return np.stack([x[..., 3], x[..., 4], x[..., 5], *acc], axis=-1)

    def step(self, x, u) -> np.ndarray:
        """One RK4 step of length ``dt`` with ``u`` held (ZOH); batch over leading dimensions."""
        x = np.asarray(x, dtype=float)
        u = np.broadcast_to(np.asarray(u, dtype=float), x.shape[:-1] + (3,))
        out = self._rk4([x[..., i] for i in range(6)], [u[..., i] for i in range(3)], np.tanh)
        return np.stack(out, axis=-1)

    def step_floats(self, x, u) -> list:
        """:meth:`step` for one robot on plain floats (a list of 6, inputs a sequence of 3): the fast path of a
        closed loop in Python, where numpy's per-call cost on a handful of numbers dominates."""
        return self._rk4(x, u, math.tanh)

    def simulate(self, x0, U) -> np.ndarray:
        """Open-loop run: inputs ``U`` (T, ..., 3) from ``x0`` (..., 6) -> states (T + 1, ..., 6)."""
        U = np.asarray(U, dtype=float)
        x = np.asarray(x0, dtype=float)
        out = np.empty((U.shape[0] + 1,) + x.shape)
        out[0] = x
        for k in range(U.shape[0]):
            x = self.step(x, U[k])
            out[k + 1] = x
        return out

    def linear(self, x=None, u=None):
        """Eq. 37-39 linearised at the state ``x`` (default rest at the origin) and input ``u``, as a continuous
        ``control.StateSpace`` of the deviations; outputs the joint positions ``(theta, R, Z)``.

        ``u`` defaults to :meth:`inverse_dynamics` at ``x`` with zero acceleration (at rest: gravity on Z), the
        input that keeps the velocities constant. The Jacobian is the derivative of :meth:`derivative`, the
        smoothed Coulomb friction included: at a zero velocity its slope ``F / v_c`` dominates the viscous ``b``
        (the sticking friction seen as a stiff damper). Needs python-control (ImportError naming the extra
        ``flexctl[control]`` otherwise).
        """
        x = np.zeros(6) if x is None else v.vector(x, "x", 6)
        if not np.all(np.isfinite(x)):
            raise ValueError("x: must be finite")
        u = self.inverse_dynamics(x[:3], x[3:], np.zeros(3)) if u is None else v.vector(u, "u", 3)
        if not np.all(np.isfinite(u)):
            raise ValueError("u: must be finite")
        r, thd, rd, zd = (float(x[i]) for i in (1, 3, 4, 5))
        mr, ivc = self._mr, self._inv_vc
        sech2 = [1.0 - math.tanh(w * ivc) ** 2 for w in (thd, rd, zd)]
        den = self._i0 + mr * r * r
        num = float(u[0]) - 2.0 * mr * r * rd * thd - self.b_theta * thd - self.F_theta * math.tanh(thd * ivc)
        a = np.zeros((6, 6))
        a[0:3, 3:6] = np.eye(3)
        a[3, 1] = -2.0 * mr * rd * thd / den - num * 2.0 * mr * r / den**2
        a[3, 3] = (-2.0 * mr * r * rd - self.b_theta - self.F_theta * ivc * sech2[0]) / den
        a[3, 4] = -2.0 * mr * r * thd / den
        a[4, 1] = thd * thd
        a[4, 3] = 2.0 * r * thd
        a[4, 4] = -(self.b_R + self.F_R * ivc * sech2[1]) / mr
        a[5, 5] = -(self.b_Z + self.F_Z * ivc * sech2[2]) / self.M4
        b = np.zeros((6, 3))
        b[3, 0], b[4, 1], b[5, 2] = 1.0 / den, 1.0 / mr, 1.0 / self.M4
        c = np.hstack([np.eye(3), np.zeros((3, 3))])
        return state_space(a, b, c, states=["theta", "R", "Z", "theta_dot", "R_dot", "Z_dot"],
                           inputs=["tau", "f_R", "f_Z"], outputs=["theta", "R", "Z"], what="RThetaZRobot.linear()")

    def energy(self, x) -> np.ndarray:
        """Kinetic plus potential energy ``T + M4 g Z``, J, shape (...)."""
        x = np.asarray(x, dtype=float)
        m = self.mass_matrix_diagonal(x[..., :3])
        return 0.5 * np.sum(m * x[..., 3:] ** 2, axis=-1) + self.M4 * self.g * x[..., 2]

    # -- kinematics ----------------------------------------------------------------------------------------
    @staticmethod
    def forward_kinematics(q) -> np.ndarray:
        """End-effector position ``(R cos theta, R sin theta, Z)``, m, shape (..., 3)."""
        q = np.asarray(q, dtype=float)
        th, r = q[..., 0], q[..., 1]
        return np.stack([r * np.cos(th), r * np.sin(th), q[..., 2]], axis=-1)

    @staticmethod
    def inverse_kinematics(p, p_dot=None, p_ddot=None):
        """Joint coordinates (and rates, accelerations) of Cartesian ``p`` (..., 3) and its derivatives.

        ``theta = atan2(y, x)`` unwrapped along the leading (time) axis when ``p`` is 2-D or more,
        ``R = hypot(x, y)``, ``Z = z``; the rates and accelerations by the chain rule
        (``R R' = x x' + y y'``, ``R^2 theta' = x y' - y x'`` and their derivatives). ``R`` must stay > 0.

        Returns ``q`` alone, or ``(q, qd)`` / ``(q, qd, qdd)`` when the derivatives are given.
        """
        p = np.asarray(p, dtype=float)
        x, y = p[..., 0], p[..., 1]
        r = np.hypot(x, y)
        if not np.all(r > 0.0):
            raise ValueError("p: the end effector must stay off the theta axis (R > 0)")
        th = np.arctan2(y, x)
        if th.ndim >= 1:
            th = np.unwrap(th, axis=0)
        q = np.stack([th, r, p[..., 2]], axis=-1)
        if p_dot is None:
            return q
        pd = np.asarray(p_dot, dtype=float)
        xd, yd = pd[..., 0], pd[..., 1]
        rd = (x * xd + y * yd) / r
        thd = (x * yd - y * xd) / (r * r)
        qd = np.stack([thd, rd, pd[..., 2]], axis=-1)
        if p_ddot is None:
            return q, qd
        pdd = np.asarray(p_ddot, dtype=float)
        xdd, ydd = pdd[..., 0], pdd[..., 1]
        rdd = (xd * xd + yd * yd + x * xdd + y * ydd - rd * rd) / r
        thdd = (x * ydd - y * xdd - 2.0 * r * rd * thd) / (r * r)
        return q, qd, np.stack([thdd, rdd, pdd[..., 2]], axis=-1)
