"""Mirror-descent integral sliding mode on the three-joint PMDC arm (Nazin, Alazki & Poznyak (2023), sec. 6).

Set-up
------
Plant: :class:`flexctl.papers.plants.PmdcArm` (Fig. 1; point masses, PMDC motors of sec. 6.5 in the reading its docstring
states: one geared motor per joint, gear ratios 50, 44, 57, torque constants 0.02, 0.08, 0.04 N m/A, back-EMF
constants 0.070, 0.140, 0.151 V s/rad, 2 mH, 1 Ohm; air resistance of eq. 36, uniform disturbance in [-0.8, 0.8] N m
per joint, redrawn every control step from a seeded generator), RK4 at the control period ``DT = 1 ms``,
``T_END = 10 s``.

Task (eq. 33-34): the tip tracks the ellipse (here a circle) ``x* = x0 + r0 sin(w t)``, ``y* = y0 + r0 cos(w t)``,
``z* = z0``, ``r0 = 0.4`` m, ``w = 1`` rad/s, in Cartesian space, with the cost ``F(d1) = sum |d1_i|`` (loss
``"l1"``, subgradient ``sign(d1)``) and the admissible ball ``||d1|| <= r = 0.6`` m.

Controller: ``flexctl._core.MirrorDescentIsm`` (or :class:`flexctl.reference.MirrorDescentIsm` when the compiled core
has no such class) on ``x1 = p`` (tip position, eq. 35), ``x2 = p'`` (``J(q) q'``): its output ``u`` is the commanded
tip acceleration. A model-based inner loop turns it into joint torques, ``tau = D J^-1 (u - J' q') + C q' + G``
(the paper's eq. 31 writes the plant as ``x2' = D^-1 (u + ...)`` for the same purpose), and the voltage law of
eq. 27-29 (:meth:`PmdcArm.voltage`) into armature voltages. What the controller does not know, its ``f``: the
disturbance and the air drag mapped to the tip, ``J D^-1 (vartheta - air)``, and the torque ramp within each step
(the current follows the held voltage). Along the path ``max ||J D^-1||_inf`` is about 2.9 (m/s^2 per N m), so
``max |f_i| ~ 2.3`` m/s^2: ``c0 = 3``, ``c1 = c2 = 0``, ``rho = 0.5`` (``k_t = 3.5``), exact ``Sign``.

Values the paper leaves inconsistent, and the choices
-----------------------------------------------------
* Centre: the paper's ``x0 = (0.35, 2.35, 0.8)`` is 2.5 m from the shoulder, out of reach of ``l1 + l2 = 1.02`` m.
  Chosen ``(0.2, 0, 0.45)``: the circle stays 0.49-0.75 m from the shoulder and 0.2 m or more from the base axis
  (the Jacobian is far from singular; the base turns once per revolution).
* ``theta``: the paper's ``1e-3`` makes the first control samples ~1/theta large. Chosen ``theta = 0.1``.
* Initial state: the paper's ``d1(0)``, ``d2(0)`` give ``||eta|| = 1.06 > r``, violating its own eq. 19. Chosen: the
  arm at rest (``q' = 0``, currents holding it against gravity), the tip offset by ``d1(0) = (0.05, -0.05, 0.05)`` m
  from the reference start (elbow up), so ``d2(0) = -x2*(0) = (-0.4, 0, 0)`` m/s and
  ``eta = theta d2(0) + d1(0) = (0.01, -0.05, 0.05)``, ``||eta|| = 0.071 <= r``.

Published numbers (JSON)
------------------------
``t`` and ``F`` (``F(d1(t))``) every ``SUBSAMPLE`` steps; ``bound``: Theorem 2 (eq. 24),
``F(P(eta)) + theta / (t + theta) (F(d1(0)) - F(P(eta)))``; ``strong_bound``: the same proof with the comparison
point ``d* = 0`` (the minimiser of F over D, assumption A5), ``(theta F(d1(0)) + ||eta||^2 / 2) / (t + theta)``;
``allowance``: the discretisation allowance (below); ``max_abs_s`` (max over the run and the components of
``|s_i|``), ``max_norm_d1``, ``radius``, ``rms_error`` (RMS of ``||d1||`` over the last 5 s, m), ``peak_voltage``
(max ``|v_a|``, V), ``peak_current`` (max ``|I_a|``, A), and ``smc_rms_error``, ``smc_max_abs_s`` for plain sliding
mode control on the same plant, inner loop, disturbance sequence and gain: ``s = d2 + c d1`` with
``c = 1/theta = 10`` /s and ``u = x2*' - c d2 - k_t Sign(s)``.

The discretisation band of s and the allowance
----------------------------------------------
Sampled at ``dt`` with exact Sign, ``s`` is not 0 but chatters. Between samples
``s' = (t + theta)(f - k_t Sign(s))`` moves each component by at most ``(t + theta)(k_t + |f_i|) dt``. Here the
torque also lags: under the voltage of eq. 27-29, held over the step, the current moves from one command to the next
across the step (an exponential arc of time constant ``L_a / R_a = 2`` ms, reaching the command at its end), so the
plant sees roughly the mean of two successive commands, and a Sign flip (a jump of ``2 k_t``) adds up to ``k_t`` to
``|f_i|``. Hence the band (:func:`s_band`) ``|s_i(t)| <= (t + theta)(2 k_t + f_max) dt``; the run stays within it
(about 0.8 of it).

The drive
---------
The exact Sign switches the commanded tip acceleration by ``2 k_t = 7`` m/s^2 per axis from one sample to the next,
and the voltage law realises each step's torque within the step: after the first second the armature voltages
chatter about their back-EMF and resistive part with a standard deviation of 4-7 V (sample-to-sample jumps up to
~30 V on the base motor, whose 50:1 gear and 0.02 N m/A give the least torque per ampere). ``|I_a|`` peaks at about
7 A at 0.16 s, while ``1 / (t + theta)`` in ``u`` is still large (after 0.5 s at most 4.7 A; holding the arm takes
up to 2.7 A), and ``|v_a|`` at about 22 V: a 24-48 V servo drive's range. With the printed matrices read literally
(:meth:`PmdcArm.as_printed`) the same run needs ~1e9 V and ~1e6 A.

In the proof of Theorems 1-2 a residual ``s`` enters through ``(t + theta) d1' + d1 = P(w) + s``: the velocity
``d2`` is off the ideal regime by ``s / (t + theta)``, at most ``(2 k_t + f_max) dt`` per component, and the
derivative of the Bregman term gains ``a.s``. Bounding ``a.s`` by ``||s||_1`` at every instant gives an extra
``n (2 k_t + f_max) dt (t + theta) / 2``, which grows with t only because it assumes ``s`` never changes sign; in
the sampled loop ``s`` changes sign every few samples and ``a.s`` averages out. The stated allowance is one band's
worth in the 1-norm, ``n (2 k_t + f_max) dt`` (n = 3; ``k_t = 3.5``, ``f_max = c0 = 3``, ``dt = 1e-3``: 0.030 m); the
run's largest ``F - min(bound, strong_bound)`` is about 0.002 m, and it shrinks with ``dt``.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _core, reference, sim
from ... import plot as fplot
from ..plants import PmdcArm

NAME = "mirror-descent-arm"
SUMMARY = "mirror-descent ISM tracking a circle with the 3-joint PMDC arm (Nazin et al. 2023, sec. 6) vs plain SMC"

DT = 1e-3
T_END = 10.0
CENTRE = (0.2, 0.0, 0.45)
R0 = 0.4
OMEGA = 1.0
RADIUS = 0.6
THETA = 0.1
C0, C1, C2, RHO = 3.0, 0.0, 0.0, 0.5
#: Largest |f_i| the gain is designed for (m/s^2): ``c0``.
F_MAX = C0
D1_0 = (0.05, -0.05, 0.05)
ELBOW = "up"
SMC_SLOPE = 1.0 / THETA
RMS_WINDOW = 5.0
SUBSAMPLE = 50
N = 3


def gain() -> float:
    """``k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho`` (c1 = c2 = 0 here)."""
    return C0 + RHO


def allowance() -> float:
    """``n (2 k_t + f_max) dt`` (module docstring)."""
    return N * (2.0 * gain() + F_MAX) * DT


def s_band(t) -> np.ndarray:
    """``(t + theta)(2 k_t + f_max) dt``: the per-component chattering band of the sampled ``s`` at time ``t``
    (module docstring)."""
    return (np.asarray(t, dtype=float) + THETA) * (2.0 * gain() + F_MAX) * DT


def reference_path(t: float):
    """Position, velocity and acceleration of the circle (eq. 33) at ``t``."""
    sw, cw = math.sin(OMEGA * t), math.cos(OMEGA * t)
    x0, y0, z0 = CENTRE
    p = np.array([x0 + R0 * sw, y0 + R0 * cw, z0])
    v = np.array([R0 * OMEGA * cw, -R0 * OMEGA * sw, 0.0])
    a = np.array([-R0 * OMEGA**2 * sw, -R0 * OMEGA**2 * cw, 0.0])
    return p, v, a


def controller():
    """The mirror-descent ISM of the demo (the compiled core when it has the class)."""
    cls = getattr(_core, "MirrorDescentIsm", None) or reference.MirrorDescentIsm
    return cls(DT, RADIUS, THETA, C0, C1, C2, RHO, loss="l1")


class _PlainSmc:
    """``s = d2 + c d1``, ``u = x2*' - c d2 - k_t Sign(s)``: the comparison, with the same gain."""

    def __init__(self, c: float):
        self.c = c
        self.s = np.zeros(N)

    def step(self, x1, x2, r1, r2, r2d):
        d1, d2 = x1 - r1, x2 - r2
        self.s = d2 + self.c * d1
        kt = C0 + C1 * np.linalg.norm(x1) + C2 * np.linalg.norm(x2) + RHO
        return r2d - self.c * d2 - kt * np.sign(self.s)


def initial_state(arm: PmdcArm) -> np.ndarray:
    p0, _, _ = reference_path(0.0)
    q = arm.inverse_kinematics(p0 + np.array(D1_0), ELBOW)
    return np.concatenate((q, np.zeros(3), arm.holding_current(q)))


def reference_paths(t):
    """:func:`reference_path` at every time of ``t`` at once: arrays of shape ``(len(t), 3)``."""
    t = np.asarray(t, dtype=float)
    sw, cw = np.sin(OMEGA * t), np.cos(OMEGA * t)
    x0, y0, z0 = CENTRE
    zero = np.zeros_like(t)
    p = np.stack((x0 + R0 * sw, y0 + R0 * cw, np.full_like(t, z0)), axis=1)
    v = np.stack((R0 * OMEGA * cw, -R0 * OMEGA * sw, zero), axis=1)
    a = np.stack((-R0 * OMEGA**2 * sw, -R0 * OMEGA**2 * cw, zero), axis=1)
    return p, v, a


def simulate(method: str = "mirror-descent", t_end: float = T_END, dt: float = DT) -> dict:
    """One closed-loop run; ``method`` is ``"mirror-descent"`` or ``"smc"``. Arrays at every step ``t_k = k dt``;
    ``peak_voltage`` and ``peak_current``: the largest ``|v_a|`` applied and ``|I_a|`` reached (at the samples)."""
    if method not in ("mirror-descent", "smc"):
        raise ValueError(f"method: expected 'mirror-descent' or 'smc', got {method!r}")
    n = int(round(t_end / dt))
    t = sim.time_vector(n, dt)
    arm = PmdcArm()  # the same seed: both methods see the same disturbance sequence
    ctl = controller() if method == "mirror-descent" else _PlainSmc(SMC_SLOPE)
    xs = [float(a) for a in initial_state(arm)]
    dist = arm.disturbance(n).tolist()
    ref_p, ref_v, ref_a = reference_paths(t)
    tips = np.empty((n, N))
    ss = np.empty((n, N))
    vmax = 0.0
    imax = max(abs(a) for a in xs[6:9])
    tip_state, torque, voltage, advance = arm._tip_state, arm._task_space_torque, arm._voltage, arm._advance
    for k in range(n):
        # the tip (eq. 35) and its velocity J q'
        p, pd, jac, bias = tip_state(xs[0:3], xs[3:6])
        u = ctl.step(np.array(p), np.array(pd), ref_p[k], ref_v[k], ref_a[k])
        tips[k] = p
        ss[k] = ctl.s
        # inner loop: the commanded tip acceleration as torques, then as voltages (eq. 27-29)
        tau = torque(xs, u.tolist(), (jac, bias))
        va = voltage(xs, tau, dt)
        vmax = max(vmax, abs(va[0]), abs(va[1]), abs(va[2]))
        xs = advance(xs, va, dist[k], dt)
        if not math.isfinite(sum(xs)):  # NaN from _advance, or an overflow
            raise ValueError(f"dt: the closed loop diverged at t = {t[k]:.4g} s")
        imax = max(imax, abs(xs[6]), abs(xs[7]), abs(xs[8]))
    out = {"t": t, "d1": tips - ref_p, "s": ss, "peak_voltage": vmax, "peak_current": imax}
    if method == "mirror-descent":
        out["eta"] = np.asarray(ctl.eta, dtype=float)
        out["fault_count"] = int(ctl.fault_count)
    return out


def rms_tail(t, d1) -> float:
    """RMS of ``||d1||`` over the last ``RMS_WINDOW`` seconds."""
    sel = np.asarray(t) >= (t[-1] - RMS_WINDOW)
    return float(np.sqrt(np.mean(np.sum(np.asarray(d1)[sel] ** 2, axis=1))))


def run() -> dict:
    md = simulate("mirror-descent")
    smc = simulate("smc")
    t, d1, eta = md["t"], md["d1"], md["eta"]
    F = np.sum(np.abs(d1), axis=1)
    f0 = float(F[0])
    peta = reference.mirror_descent_ism.project(eta, RADIUS)
    f_eta = float(np.sum(np.abs(peta)))
    bound = f_eta + THETA / (t + THETA) * (f0 - f_eta)
    strong = (THETA * f0 + 0.5 * float(eta @ eta)) / (t + THETA)
    sub = slice(None, None, SUBSAMPLE)
    return {
        "t": t[sub].tolist(),
        "F": F[sub].tolist(),
        "bound": bound[sub].tolist(),
        "strong_bound": strong[sub].tolist(),
        "allowance": allowance(),
        "max_abs_s": float(np.max(np.abs(md["s"]))),
        "max_norm_d1": float(np.max(np.linalg.norm(d1, axis=1))),
        "radius": RADIUS,
        "rms_error": rms_tail(t, d1),
        "peak_voltage": md["peak_voltage"],
        "peak_current": md["peak_current"],
        "smc_rms_error": rms_tail(smc["t"], smc["d1"]),
        "smc_max_abs_s": float(np.max(np.abs(smc["s"]))),
    }


def report(metrics: dict) -> str:
    m = metrics
    return "\n".join([
        f"mirror-descent ISM: rms error (last {RMS_WINDOW:g} s) {m['rms_error']:.3e} m, max |s| {m['max_abs_s']:.3e}, "
        f"max ||d1|| {m['max_norm_d1']:.4f} m (ball r = {m['radius']:g}), peak voltage {m['peak_voltage']:.3g} V, "
        f"peak current {m['peak_current']:.3g} A",
        f"plain SMC (s = d2 + {SMC_SLOPE:g} d1, same gain): rms error {m['smc_rms_error']:.3e} m, "
        f"max |s| {m['smc_max_abs_s']:.3e}",
        f"F(d1) at t = {m['t'][-1]:.2f} s: {m['F'][-1]:.3e}; Theorem 2 bound {m['bound'][-1]:.3e}, "
        f"O(1/t) bound {m['strong_bound'][-1]:.3e}, allowance {m['allowance']:.3e}",
    ])


def plot(metrics: dict, path: str) -> None:
    bound, strong = np.asarray(metrics["bound"]), np.asarray(metrics["strong_bound"])
    allowance = metrics["allowance"]
    strong_label = "(theta F(0) + |eta|^2/2)/(t + theta) + allowance"
    traces = {"F(d1(t)) = sum |d1_i|": metrics["F"], "Theorem 2 bound + allowance": bound + allowance,
              strong_label: strong + allowance, "Theorem 2 bound (eq. 24)": bound, "O(1/t) bound": strong}
    styles = {"Theorem 2 bound + allowance": {"ls": "--"}, strong_label: {"ls": ":"},
              "Theorem 2 bound (eq. 24)": {"ls": "--", "color": "C1", "lw": 0.7},
              "O(1/t) bound": {"ls": ":", "color": "C2", "lw": 0.7}}
    fplot.responses(metrics["t"], traces, styles=styles, logy=True, ylabel="F [m]",
                    title="mirror-descent ISM, PMDC arm (Nazin, Alazki & Poznyak 2023, sec. 6)", path=path)
