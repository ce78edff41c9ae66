"""Sliding-mode repetitive learning control on the R-theta-Z direct-drive robot (the sliding-mode repetitive
learning paper, ASME J. Dyn. Syst. Meas. Control 122, 2000, sec. 3.2, Fig. 4, 5, 8-14).

Set-up
------
Plant :class:`flexctl.papers.plants.RThetaZRobot` (stated masses and friction; RK4 at the 1 ms control step), the
reference in joint space by inverse kinematics of a Cartesian path repeated every ``T = 10 s``, 10 periods,
the robot at rest on the path's start point at t = 0 and the controllers fresh (no integral, no learning):
the largest error of the first period (about 1.6 mm in its first second) is Z sagging under gravity until
the Gamma integral catches it.

* **Spatial circle** (Fig. 5): centre ``(0.25, 0, 0) m``, radius 0.1 m, its plane tilted 45 deg about the
  y axis: ``p = c + R (cos phi (cos 45, 0, sin 45) + sin phi (0, 1, 0))``, starting at ``phi = 0``. The
  speed along the path is the trapezoid of Fig. 4(a) with ``v_max = 0.068 m/s``; the ramp time is chosen so
  that the path closes in one period: ``v_max (T - t_r) = 2 pi R`` gives ``t_r = 0.760 s``.
* **Planar square** (sec. 3.2 (2)): side 0.1 m in the x-z plane (theta held at 0: the R slider and Z do the
  work, and each corner reverses one of them), centred on ``(0.25, 0, 0)``, at ``v_max = 0.05 m/s``; the
  slider stops at every corner ("decelerating approaching followed by accelerating departure"), each side a
  trapezoid of ``T/4 = 2.5 s``, so ``t_r = 2.5 - 0.1/0.05 = 0.5 s``.

Controllers, all at 1 ms with the paper's gains (sec. 3.1): ``Lambda = Gamma = diag(30, 30, 30)``,
``Q = diag(1, 1, 1)``, ``K = diag(100, 350, 380)``, ``K_L = diag(150, 850, 950)``, ``alpha = 5``,
``N = 100``, ``m = 2`` (span 1 s):

* ``learning``: :class:`flexctl._core.RepetitiveLearningSmc` (the reference when the core lacks it) with the
  paper's ``K_L``;
* ``smc``: the same controller with ``K_L = 0``, i.e. the plain sliding-mode law of eq. 36 with the same
  gains and no feedforward;
* ``fast``: ``K_L = 15 K = diag(1500, 5250, 5700)``, the stated faster learning (see below).

Choices the paper leaves open: ``delta = 0.01`` (the smoothing of sgn(s), in the units of s), actuator
limits ``+-100 N m``, ``+-300 N``, ``+-300 N``, no anti-windup bound (the paper has none).

Why a faster K_L is run too
---------------------------
The one-period map of the learning law on the constant part of the error has the gain
``K_L (T/N) / (m K)`` (the update sums ``K_L s alpha dt`` over a period into hats of width ``T/N``, the
kernel transform integrates them over its area ``1/m``, and the feedback turns a feedforward error ``dw``
into ``s = dw / K``): 0.075, 0.12 and 0.125 for the paper's gains, so the learning removes only about 10 %
per period of what the feedback leaves, where the paper saw "no significant improvement after five
iterations". With ``K_L = 15 K`` the gain is 0.75 per period and the learning settles within a few periods.

Where learning and the Gamma integral fight (gravity on Z)
----------------------------------------------------------
Both the hat coefficients (eq. 45, driven by ``s``) and the error integral of eq. 46 (driven by ``e``)
integrate the constant part of the error, and they meet over gravity, ``M4 g``. The integral, with the
faster rate ``K Gamma`` in the first period, takes gravity first; but ``s = e' + Lambda e + Gamma z``
contains the integral itself, so as long as the integral holds a share, ``s`` has the mean ``Gamma z`` and
the learning keeps integrating it: the only joint equilibrium has ``z = 0``, the learned feedforward holding
all of gravity. The hand-over runs at the learning's rate: the integral's share shrinks by about
``1 - K_L (T/N) / (m K) = 0.875`` per period with the paper's Z gains (from 22 N to 7 N over ten
periods), within three periods with ``K_L = 15 K``. Until it is over, every period starts with the
integral's share in ``s``, i.e. a learning that is partly spent on re-learning what the integral gives
back. ``run()["gravity_z"]`` reports the split per period.

Metrics (``run()``)
-------------------
``"circle"`` and ``"square"``: per period ``{"period", "rms_learning", "max_learning", "rms_smc",
"max_smc"}``, the Cartesian tracking error ``|p(q) - p_d|`` in metres. ``"fast"``: the ``K_L = 15 K``
runs, per period ``{"period", "rms", "max"}``. ``"corners"``: per period the largest error within 0.25 s
of a corner of the square (``learning``, ``smc``, ``fast``). ``"feedforward"``: per period the distance of
the learned feedforward from the plant's inverse-dynamics input ``w_d(t)`` of the reference (rms over the
period and the axes of ``(w_hat - w_d) / rms(w_d)`` per axis, over the axes whose ``w_d`` is not zero;
``learning`` and ``fast``).
``"gravity_z"``: per period the means over the period of the learned Z feedforward (``learned``) and of
the feedback ``u - w_hat`` (``feedback``; over a period the means of ``e`` and ``e'`` are ~0, so this is the
integral's share ``-K Gamma z``), against ``M4 g``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ... import _core
from ... import plot as fplot
from ... import reference as _reference
from ..plants import RThetaZRobot

NAME = "learning-robot"
SUMMARY = "sliding-mode repetitive learning vs plain SMC on the R-theta-Z robot: spatial circle and planar square"

DT = 1e-3
PERIOD = 10.0
PERIODS = 10
LAMBDA = (30.0, 30.0, 30.0)
GAMMA = (30.0, 30.0, 30.0)
Q = (1.0, 1.0, 1.0)
K = (100.0, 350.0, 380.0)
K_L = (150.0, 850.0, 950.0)
FAST_FACTOR = 15.0
K_L_FAST = tuple(FAST_FACTOR * k for k in K)
ALPHA = 5
N_SHAPES = 100
KERNEL_SLOPE = 2.0
DELTA = 0.01
U_MAX = (100.0, 300.0, 300.0)
CENTRE = (0.25, 0.0, 0.0)
RADIUS = 0.1
TILT = math.radians(45.0)
V_CIRCLE = 0.068
SIDE = 0.1
V_SQUARE = 0.05
CORNER_WINDOW = 0.25
VARIANTS = ("learning", "smc", "fast")
PATHS = ("circle", "square")


def controller_class():
    """The compiled core when it has the controller, else the numpy reference."""
    return getattr(_core, "RepetitiveLearningSmc", _reference.RepetitiveLearningSmc)


def controller(k_l=K_L):
    """The paper's controller with learning gain ``k_l`` (0: plain sliding-mode control)."""
    k_l = np.broadcast_to(np.asarray(k_l, dtype=float), (3,)).copy()
    return controller_class()(DT, PERIOD, N_SHAPES, ALPHA, KERNEL_SLOPE, np.array(LAMBDA), np.array(GAMMA),
                              np.array(Q), np.array(K), k_l, DELTA, -np.array(U_MAX), np.array(U_MAX))


def trapezoid(t, duration: float, distance: float, v_max: float):
    """Arc length, speed and acceleration of the trapezoidal speed profile of Fig. 4 over ``[0, duration]``:
    ramps of ``t_r = duration - distance / v_max`` at both ends, so that the distance covered is ``distance``."""
    t_r = duration - distance / v_max
    if not 0.0 < t_r <= 0.5 * duration:
        raise ValueError(f"v_max: {v_max} cannot cover {distance} in {duration} with a trapezoid")
    a = v_max / t_r
    t = np.asarray(t, dtype=float)
    up, down = t < t_r, t > duration - t_r
    rest = duration - t
    s = np.where(up, 0.5 * a * t * t, np.where(down, distance - 0.5 * a * rest * rest, 0.5 * a * t_r * t_r
                                               + v_max * (t - t_r)))
    v = np.where(up, a * t, np.where(down, a * rest, v_max))
    acc = np.where(up, a, np.where(down, -a, 0.0))
    return s, v, acc


def circle(t):
    """Cartesian position, velocity, acceleration (each (n, 3)) of the tilted circle at times ``t`` in one period."""
    s, v, a = trapezoid(t, PERIOD, 2.0 * math.pi * RADIUS, V_CIRCLE)
    phi, w, wd = s / RADIUS, v / RADIUS, a / RADIUS
    u = np.array([math.cos(TILT), 0.0, math.sin(TILT)])
    n = np.array([0.0, 1.0, 0.0])
    c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
    p = np.array(CENTRE) + RADIUS * (c * u + sn * n)
    tangent = -sn * u + c * n
    normal = -(c * u + sn * n)
    return p, RADIUS * w[:, None] * tangent, RADIUS * (wd[:, None] * tangent + (w * w)[:, None] * normal)


def square_corners() -> np.ndarray:
    """The square's corners in path order (the first repeated at the end), (5, 3)."""
    h = 0.5 * SIDE
    c = np.array(CENTRE)
    return c + np.array([[-h, 0, -h], [h, 0, -h], [h, 0, h], [-h, 0, h], [-h, 0, -h]])


def square(t):
    """Cartesian position, velocity, acceleration of the square at times ``t`` in one period: each side a
    trapezoid of T/4 starting and ending at rest."""
    t = np.asarray(t, dtype=float)
    quarter = PERIOD / 4.0
    side = np.minimum((t // quarter).astype(int), 3)
    s, v, a = trapezoid(t - side * quarter, quarter, SIDE, V_SQUARE)
    corners = square_corners()
    d = (corners[1:] - corners[:-1]) / SIDE
    return corners[side] + s[:, None] * d[side], v[:, None] * d[side], a[:, None] * d[side]


@functools.lru_cache(maxsize=None)
def plant() -> RThetaZRobot:
    return RThetaZRobot(dt=DT)


@functools.lru_cache(maxsize=None)
def reference(path: str):
    """Joint reference over one period (``P`` steps): q_d, q_d', q_d'', the Cartesian p_d and w_d(t)."""
    steps = round(PERIOD / DT)
    t = np.arange(steps) * DT
    p, pd, pdd = (circle if path == "circle" else square)(t)
    q, qd, qdd = RThetaZRobot.inverse_kinematics(p, pd, pdd)
    return q, qd, qdd, p, plant().inverse_dynamics(q, qd, qdd)


def simulate(periods: int = PERIODS):
    """Every (path, variant) in one loop: Cartesian error (n,) per run, the learned feedforward and u per step.

    Returns a dict keyed by (path, variant) of dicts with ``error`` (n,), ``feedforward`` (n, 3) and ``u``
    (n, 3) (``feedforward`` is zero for ``smc``). The plant runs on plain floats
    (:meth:`RThetaZRobot.step_floats`): for six robots numpy's per-call cost would dominate. Cached per
    number of periods (``run()`` and ``plot()`` share one simulation).
    """
    return _simulate(int(periods))


@functools.lru_cache(maxsize=None)
def _simulate(periods: int):
    robot = plant()
    steps = round(PERIOD / DT)
    n = periods * steps
    runs = [(path, var) for path in PATHS for var in VARIANTS]
    gains = {"learning": K_L, "smc": (0.0, 0.0, 0.0), "fast": K_L_FAST}
    ctrls = [controller(gains[var]) for _, var in runs]
    learns = [var != "smc" for _, var in runs]
    refs = [tuple(a.tolist() for a in reference(path)[:4]) for path, _ in runs]
    states = [list(r[0][0]) + list(r[1][0]) for r in refs]
    err = [[] for _ in runs]
    ff = [[] for _ in runs]
    us = [[] for _ in runs]
    zero = np.zeros(3)
    e, e_dot = np.empty(3), np.empty(3)  # reused: the core converts a contiguous array much faster than a list
    step = robot.step_floats
    cos, sin, sqrt = math.cos, math.sin, math.sqrt
    for k in range(n):
        i = k % steps
        for r in range(len(runs)):
            ctrl, ref, x = ctrls[r], refs[r], states[r]
            qd, qdd, pd = ref[0][i], ref[1][i], ref[3][i]
            e[0], e[1], e[2] = x[0] - qd[0], x[1] - qd[1], x[2] - qd[2]
            e_dot[0], e_dot[1], e_dot[2] = x[3] - qdd[0], x[4] - qdd[1], x[5] - qdd[2]
            u = ctrl.step(e, e_dot)
            ff[r].append(ctrl.feedforward if learns[r] else zero)
            us[r].append(u)
            dx, dy, dz = x[1] * cos(x[0]) - pd[0], x[1] * sin(x[0]) - pd[1], x[2] - pd[2]
            err[r].append(sqrt(dx * dx + dy * dy + dz * dz))  # the error of the state u was computed from
            states[r] = step(x, u.tolist())
    return {run: {"error": np.array(err[r]), "feedforward": np.array(ff[r]), "u": np.array(us[r])}
            for r, run in enumerate(runs)}


def _per_period(a: np.ndarray, steps: int) -> np.ndarray:
    return a[: (a.shape[0] // steps) * steps].reshape(-1, steps, *a.shape[1:])


def corner_mask(steps: int) -> np.ndarray:
    """Steps of a period within CORNER_WINDOW of a corner of the square (t = 0, T/4, T/2, 3T/4, T)."""
    t = np.arange(steps) * DT
    corners = np.arange(5) * PERIOD / 4.0
    return np.min(np.abs(t[:, None] - corners[None, :]), axis=1) <= CORNER_WINDOW


def metrics_from(sim: dict, periods: int = PERIODS) -> dict:
    steps = round(PERIOD / DT)
    out: dict = {}
    fast: dict = {}
    for path in PATHS:
        e = {var: _per_period(sim[(path, var)]["error"], steps) for var in VARIANTS}
        out[path] = [{"period": p + 1,
                      "rms_learning": float(np.sqrt(np.mean(e["learning"][p] ** 2))),
                      "max_learning": float(np.max(e["learning"][p])),
                      "rms_smc": float(np.sqrt(np.mean(e["smc"][p] ** 2))),
                      "max_smc": float(np.max(e["smc"][p]))} for p in range(periods)]
        fast[path] = [{"period": p + 1, "rms": float(np.sqrt(np.mean(e["fast"][p] ** 2))),
                       "max": float(np.max(e["fast"][p]))} for p in range(periods)]
    out["fast"] = dict(fast, K_L=list(K_L_FAST), factor_of_K=FAST_FACTOR)
    mask = corner_mask(steps)
    e_sq = {var: _per_period(sim[("square", var)]["error"], steps) for var in VARIANTS}
    out["corners"] = [{"period": p + 1, **{var: float(np.max(e_sq[var][p][mask])) for var in VARIANTS}}
                      for p in range(periods)]
    out["feedforward"] = {}
    for path in PATHS:
        w_d = reference(path)[4]
        scale = np.sqrt(np.mean(w_d ** 2, axis=0))
        used = scale > 1e-9 * scale.max()  # the square's theta axis is at rest: w_d = 0 there
        rows = []
        for p in range(periods):
            row = {"period": p + 1}
            for var in ("learning", "fast"):
                w = _per_period(sim[(path, var)]["feedforward"], steps)[p]
                row[var] = float(np.sqrt(np.mean(((w - w_d)[:, used] / scale[used]) ** 2)))
            rows.append(row)
        out["feedforward"][path] = rows
    # gravity on Z: the learned mean against the feedback's, u - w_hat = -Q s/(|s| + delta) - K s (no clamping
    # here); over a period the means of e' and e are ~0, so the feedback's mean is the integral's -K Gamma z.
    robot = plant()
    grav = {"M4_g": robot.M4 * robot.g}
    for path in PATHS:
        rows = []
        for p in range(periods):
            row = {"period": p + 1}
            for var in VARIANTS:
                d = sim[(path, var)]
                w = _per_period(d["feedforward"], steps)[p][:, 2]
                u = _per_period(d["u"], steps)[p][:, 2]
                row[var] = {"learned": float(np.mean(w)), "feedback": float(np.mean(u - w))}
            rows.append(row)
        grav[path] = rows
    out["gravity_z"] = grav
    out["params"] = {"dt": DT, "period": PERIOD, "periods": periods, "Lambda": list(LAMBDA), "Gamma": list(GAMMA),
                     "Q": list(Q), "K": list(K), "K_L": list(K_L), "alpha": ALPHA, "n_shapes": N_SHAPES,
                     "kernel_slope": KERNEL_SLOPE, "delta": DELTA, "u_max": list(U_MAX),
                     "controller": f"{controller_class().__module__}.{controller_class().__name__}",
                     "learning_gain_per_period": [kl * (PERIOD / N_SHAPES) / (KERNEL_SLOPE * k)
                                                  for kl, k in zip(K_L, K)]}
    return out


def run() -> dict:
    return metrics_from(simulate())


def report(metrics: dict) -> str:
    lines = []
    for path in PATHS:
        lines.append(f"{path}: Cartesian error per period, mm (learning K_L = {list(K_L)}, plain SMC, "
                     f"fast K_L = {FAST_FACTOR:g} K)")
        lines.append(f"{'period':>6s} {'rms learn':>10s} {'max learn':>10s} {'rms smc':>10s} {'max smc':>10s} "
                     f"{'rms fast':>10s} {'max fast':>10s}")
        for row, f in zip(metrics[path], metrics["fast"][path]):
            lines.append(f"{row['period']:6d} {1e3 * row['rms_learning']:10.3f} {1e3 * row['max_learning']:10.3f} "
                         f"{1e3 * row['rms_smc']:10.3f} {1e3 * row['max_smc']:10.3f} {1e3 * f['rms']:10.3f} "
                         f"{1e3 * f['max']:10.3f}")
    lines.append("square corners (max error within 0.25 s of a corner), mm: "
                 + ", ".join(f"{c['period']}: {1e3 * c['learning']:.2f}/{1e3 * c['smc']:.2f}/{1e3 * c['fast']:.2f}"
                             for c in metrics["corners"]) + "  (learning/smc/fast)")
    for path in PATHS:
        lines.append(f"{path}: feedforward distance to w_d per period (learning/fast): "
                     + ", ".join(f"{r['learning']:.3f}/{r['fast']:.3f}" for r in metrics["feedforward"][path]))
    g = metrics["gravity_z"]
    last = g["circle"][-1]
    lines.append(f"gravity on Z (M4 g = {g['M4_g']:.2f} N), circle, last period: learned mean "
                 f"{last['learning']['learned']:.2f} N (fast {last['fast']['learned']:.2f} N), integral share "
                 f"{last['learning']['feedback']:.2f} N (fast {last['fast']['feedback']:.2f} N)")
    return "\n".join(lines)


def plot(metrics: dict, path: str) -> None:
    sim = simulate(metrics["params"]["periods"])
    steps = round(PERIOD / DT)
    t = np.arange(steps) * DT
    fig, axes = fplot.figure(2, 3, size=(15, 7), title="sliding-mode repetitive learning control, R-theta-Z "
                             "robot (ASME JDSMC 122, 2000, Fig. 8-14)")
    for row, name in enumerate(PATHS):
        mm = {"learning rms": [1e3 * r["rms_learning"] for r in metrics[name]],
              "SMC rms": [1e3 * r["rms_smc"] for r in metrics[name]],
              "fast K_L rms": [1e3 * r["rms"] for r in metrics["fast"][name]],
              "learning max": [1e3 * r["max_learning"] for r in metrics[name]]}
        fplot.learning_error(mm, periods=[r["period"] for r in metrics[name]], ylabel=None,
                             styles={"SMC rms": {"fmt": "s-"}, "fast K_L rms": {"fmt": "^-"},
                                     "learning max": {"fmt": "o--"}},
                             title=f"{name}: error per period [mm]", ax=axes[row, 0])
        last = {f"{var}, last period": 1e3 * _per_period(sim[(name, var)]["error"], steps)[-1] for var in VARIANTS}
        last["first period"] = 1e3 * _per_period(sim[(name, "learning")]["error"], steps)[0]
        fplot.responses(t, last, lw=0.8, xlabel="t in period [s]", title=f"{name}: |p - p_d| [mm]",
                        ax=axes[row, 1])
        w_d = reference(name)[4]
        w = _per_period(sim[(name, "fast")]["feedforward"], steps)[-1]
        axis = ("theta [N m]", "R [N]", "Z [N]")
        traces = {f"{kind} {label}": x[:, a] for a, label in enumerate(axis) for kind, x in
                  (("w_d", w_d), ("w_hat fast", w))}
        styles = {f"{kind} {label}": {"color": f"C{a}", "ls": ls} for a, label in enumerate(axis) for kind, ls in
                  (("w_d", "-"), ("w_hat fast", "--"))}
        fplot.responses(t, traces, styles=styles, lw=0.8, xlabel="t in period [s]",
                        title=f"{name}: learned feedforward vs inverse dynamics", ax=axes[row, 2])
    fplot.save(fig, path)
