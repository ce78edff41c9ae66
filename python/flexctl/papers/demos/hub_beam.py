"""TO-SMCPE and SI-SMCPE slewing the rotating hub-beam (Jalili & Olgac (1998) sec. 4.1, Figs. 4 and 5).

Set-up (Jalili & Olgac 1998, sec. 4.1)
--------------------------------------
Plant: :class:`flexctl.papers.plants.HubBeam` with its defaults (nonlinear A5/A6, three clamped-free modes, I_t from
eq. A9, RK4 with 10 sub-steps per control step), from rest to theta_d = pi/2, ``|T| <= 1`` N m, 1 ms control
period, 5 s (the paper's time axes).

Controller: :class:`flexctl._core.Smcpe` on the rigid-body model (eq. 19-21): M = 1, N = 2,
``x = [theta, theta']``, ``xd = [theta_d, theta_d', theta_d'']``, surface ``s = e' + a e`` with a = 10,
P = 10, k = 1, eps = 0.05, nominal ``B = 1/I_rigid_nominal`` (I_hub + the table's beam inertia,
4.075e-3 kg m^2). That nominal keeps the estimator loop stable because the gain a torque step sees within
one sample is about 1/I_high_frequency (2.1e-3) and 4.075e-3 < 2 x 2.1e-3 (the estimator loop is stable when
B_true B^-1 lies in (0, 2): with the increment form, u_k = (1 - B_true/B) u_(k-1) + ..., see
:class:`flexctl.reference.Smcpe`); the A9 value 5.777e-3 would not.

References
----------
* TO-SMCPE (Fig. 4): :class:`flexctl.reference.TimeOptimalTrajectory` (bang-bang, eq. 23-25) for
  ``theta'' = T/(gamma I_rigid_nominal)``, ``|T| <= 1``, gamma in {0, 1, 10, 100}; gamma = 0 is the raw step.
  Its duration t_s = 2 sqrt(gamma I pi/2) is 0.16, 0.51 and 1.60 s.
* SI-SMCPE (Fig. 5): the step through three ZV sequences convolved (8 impulses), one per mode of
  :meth:`HubBeam.linear_modes` (free-hub linearisation, eq. 26: 20.1, 82.8, 225.0 rad/s, undamped), the
  basic shaper of Singer & Seering that the paper cites (eq. 7, impulses pi/w apart). The staircase has zero
  desired derivatives. As a diagnostic the same shaper designed on the *clamped-free* frequencies
  (12.7, 79.8, 223.4 rad/s) is run too (``"design": "clamped-free"``): under SMCPE's tight hub-angle loop the
  beam is driven nearly as if clamped to a moving base, so that design leaves much less vibration.
* Fig. 5's TO case is taken as gamma = 100: its legend is illegible ("101i"), but its tip
  deflection axis spans +-0.04 m, which only gamma = 100 fits (gamma = 10 leaves ~0.5 m).

Metrics (per case; SI rows have ``gamma = None``)
-------------------------------------------------
* ``overshoot``: ``max(0, max theta - pi/2) / (pi/2)``, a fraction (the report prints percent).
* ``peak_torque``: ``max |T|``, N m; ``max_du``: largest ``|T_k - T_(k-1)|`` with ``T_(-1) = 0`` (at rest before
  t = 0), N m.
* ``residual_tip_vibration``: the **amplitude** of the tip deflection left once the reference has reached
  its final value, i.e. half the peak-to-peak of ``HubBeam.tip_deflection`` over the window
  ``t_ref <= t < t_ref + 1 s`` (two periods of the first mode), in m. ``t_ref`` is the profile's duration for
  TO (0 for gamma = 0: the window then holds the transient itself) and the last impulse time + 2 samples for SI
  (a split delay lands up to one sample late). ``residual_tip_peak_to_peak`` is the peak-to-peak itself.
  A fixed window makes the figure independent of the run length: the plant has no structural damping, and
  under the closed loop the amplitude is not constant after the slew (the one-sample estimator around the
  undamped beam adds a little energy to the first mode in the TO runs, +0.1 to +0.5 %/s; in the SI runs the
  higher modes' share decays). ``residual_growth_per_s`` reports it: the relative change of the amplitude per
  second between the first and the last 1 s window. Any structural damping of a real beam (0.5-2 % of
  critical, i.e. -6 to -22 %/s on the first mode) dominates that.
* ``final_error``: ``|theta(5 s) - pi/2|``, rad.
* ``peak_hub_rate`` (rad/s) and ``peak_softening = max theta'^2 / w_1^2`` (w_1 the first clamped-free
  frequency): A5's stiffness of mode 1 is ``w_1^2 - theta'^2``, so a value above 1 means the model's first mode
  went transiently *unstable* -- centrifugal softening without the longitudinal stiffening the paper neglects.
  That happens at gamma = 1 (the hub peaks above 15 rad/s): its ~1 m residual is the model's, not a real beam's.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ... import _core, shaping, sim
from ... import plot as fplot
from ..plants import HubBeam
from ...reference.time_optimal_trajectory import TimeOptimalTrajectory, at

NAME = "hub-beam"
SUMMARY = "TO-SMCPE (gamma 0/1/10/100) and SI-SMCPE slewing the nonlinear hub-beam by pi/2 (Jalili & Olgac Figs. 4-5)"

DT = 1e-3
T_END = 5.0
RESIDUAL_WINDOW = 1.0  # s, from the end of the reference
TARGET = math.pi / 2
TORQUE_MAX = 1.0
GAMMAS = (0.0, 1.0, 10.0, 100.0)
GAMMA_VS_SI = 100.0
SURFACE_A = 10.0
P_GAIN = 10.0
K_SWITCH = 1.0
EPS = 0.05
DESIGNS = ("linear-modes", "clamped-free")


@functools.lru_cache(maxsize=1)
def plant() -> HubBeam:
    return HubBeam()


def shaper(design: str = "linear-modes") -> shaping.Shaper:
    """Three ZV sequences convolved, on the free-hub linear modes (the paper's) or the clamped-free ones."""
    p = plant()
    if design == "linear-modes":
        wn, _ = p.linear_modes()
    elif design == "clamped-free":
        wn = p.frequencies
    else:
        raise ValueError(f"design: expected one of {', '.join(DESIGNS)}, got {design!r}")
    return shaping.convolve(*[shaping.zv(float(w)) for w in wn])


def trajectory(gamma: float) -> TimeOptimalTrajectory:
    return TimeOptimalTrajectory(TARGET, plant().I_rigid_nominal, TORQUE_MAX, gamma=gamma)


def controller(dt: float = DT) -> _core.Smcpe:
    return _core.Smcpe(dt, [SURFACE_A], P_GAIN, K_SWITCH, EPS, 1.0 / plant().I_rigid_nominal,
                       -TORQUE_MAX, TORQUE_MAX)


def _reference(method: str, gamma, design, n: int, dt: float) -> tuple[np.ndarray, float]:
    """(xd of shape (n, 3), time from which the reference is at its final value)."""
    if method == "TO-SMCPE":
        to = trajectory(gamma)
        return at(to, sim.time_vector(n, dt), order=2), to.duration
    if method == "SI-SMCPE":
        sh = shaper(design)
        xd = np.zeros((n, 3))
        xd[:, 0] = _core.ImpulseShaper(sh, dt).run(np.full(n, TARGET))
        return xd, sh.duration + 2 * dt
    raise ValueError(f"method: expected 'TO-SMCPE' or 'SI-SMCPE', got {method!r}")


@functools.lru_cache(maxsize=16)
def simulate(method: str, gamma=None, design=None, t_end: float = T_END, dt: float = DT):
    """Closed-loop run: (t, states, torques, t_ref), arrays read-only (cached for ``plot``)."""
    p = plant()
    n = int(round(t_end / dt))
    xd, t_ref = _reference(method, gamma, design, n, dt)
    ctl = controller(dt)
    i_rate = p.n_modes + 1  # state layout [theta, q.., theta', q'..]

    def law(k: int, state: np.ndarray) -> float:
        return float(ctl.step(np.array([state[0], state[i_rate]]), xd[k])[0])

    states, torques = p.simulate_closed_loop(law, n, dt)
    t = sim.time_vector(n + 1, dt)
    for a in (t, states, torques):
        a.setflags(write=False)
    return t, states, torques, t_ref


def case_metrics(method: str, gamma=None, design=None) -> dict:
    p = plant()
    t, states, torques, t_ref = simulate(method, gamma, design)
    theta = p.hub_angle(states)
    tip = p.tip_deflection(states)
    first = tip[(t >= t_ref) & (t < t_ref + RESIDUAL_WINDOW)]
    last = tip[t >= t[-1] - RESIDUAL_WINDOW]
    span = t[-1] - RESIDUAL_WINDOW - t_ref
    growth = (sim.peak_to_peak(last) / sim.peak_to_peak(first)) ** (1.0 / span) - 1.0 if span > 0 else None
    rate = np.max(np.abs(p.hub_rate(states)))
    return {
        "method": method,
        "gamma": gamma,
        "design": design,
        "overshoot": float(max(0.0, np.max(theta) - TARGET) / TARGET),
        "peak_torque": float(np.max(np.abs(torques))),
        "max_du": float(np.max(np.abs(np.diff(torques, prepend=0.0)))),  # from rest: T_(-1) = 0
        "residual_tip_vibration": 0.5 * sim.peak_to_peak(first),
        "residual_tip_peak_to_peak": sim.peak_to_peak(first),
        "residual_growth_per_s": growth,
        "final_error": float(abs(theta[-1] - TARGET)),
        "reference_duration": float(t_ref),
        "peak_hub_rate": float(rate),
        "peak_softening": float(rate**2 / p.frequencies[0] ** 2),
    }


def run() -> dict:
    cases = [case_metrics("TO-SMCPE", g) for g in GAMMAS]
    cases += [case_metrics("SI-SMCPE", None, d) for d in DESIGNS]
    p = plant()
    return {
        "demo": NAME,
        "dt": DT,
        "t_end": T_END,
        "target": TARGET,
        "parameters": {"a": SURFACE_A, "P": P_GAIN, "k_switch": K_SWITCH, "eps": EPS, "I_nominal": p.I_rigid_nominal,
                       "B": 1.0 / p.I_rigid_nominal, "torque_max": TORQUE_MAX,
                       "linear_modes": p.linear_modes()[0].tolist(), "clamped_free": p.frequencies.tolist(),
                       "gamma_vs_si": GAMMA_VS_SI},
        "cases": cases,
    }


def report(metrics: dict) -> str:
    lines = [f"{'method':9s} {'gamma':>6s} {'design':13s} {'overshoot %':>11s} {'peak T':>7s} {'max dT':>7s} "
             f"{'resid mm':>9s} {'final err':>9s} {'t_ref':>6s} {'rate':>6s} softening"]
    for c in metrics["cases"]:
        g = "-" if c["gamma"] is None else f"{c['gamma']:g}"
        flag = "  > 1: beyond the model's validity" if c["peak_softening"] > 1 else ""
        lines.append(
            f"{c['method']:9s} {g:>6s} {c['design'] or '-':13s} {100 * c['overshoot']:11.3f} {c['peak_torque']:7.3f} "
            f"{c['max_du']:7.3f} {1000 * c['residual_tip_vibration']:9.1f} {c['final_error']:9.2e} "
            f"{c['reference_duration']:6.3f} {c['peak_hub_rate']:6.2f} {c['peak_softening']:.3f}{flag}"
        )
    lines.append("resid = amplitude (half peak-to-peak) of the tip deflection after the reference has ended")
    return "\n".join(lines)


def plot(metrics: dict, path: str) -> None:
    p = plant()
    fig, axes = fplot.figure(2, 4, size=(16, 7), sharex=True, title="hub-beam SMCPE: top, TO-SMCPE vs gamma "
                             "(Jalili & Olgac Fig. 4); bottom, TO vs SI (Fig. 5)")
    runs = [(f"TO gamma={g:g}", ("TO-SMCPE", g, None)) for g in GAMMAS]
    runs_si = [(f"TO gamma={GAMMA_VS_SI:g}", ("TO-SMCPE", GAMMA_VS_SI, None)),
               ("SI linear modes", ("SI-SMCPE", None, "linear-modes")),
               ("SI clamped-free", ("SI-SMCPE", None, "clamped-free"))]
    titles = ("desired theta_dm [rad]", "hub angle [rad]", "torque [N m]", "tip deflection [m]")
    for row, group in enumerate((runs, runs_si)):
        panels = ({}, {}, {}, {})
        for label, key in group:
            t, states, torques, _ = simulate(*key)
            xd, _ = _reference(key[0], key[1], key[2], t.size - 1, DT)
            panels[0][label] = (t[:-1], xd[:, 0])
            panels[1][label] = (t, p.hub_angle(states))
            panels[2][label] = (t[:-1], torques)
            panels[3][label] = (t, p.tip_deflection(states))
        for col, (traces, title) in enumerate(zip(panels, titles)):
            fplot.responses(None, traces, lw=1.0 if col < 2 else 0.8, title=title, legend=col == 0,
                            xlabel="t [s]" if row == 1 else None, ax=axes[row, col])
    fplot.save(fig, path)
