"""Shaped steps on the two-mass plant (Jalili & Olgac (1998) eq. 27) under stiffness error.

A unit force step on body 1, unshaped and through ZV, ZVD, ZVDD and EI designed for the nominal
k = 1 (wn = sqrt 2 rad/s, undamped), run through the C++ shaper at dt = 1 ms (split delays) into the
exact ZOH discretisation of the plant with the true stiffness 0.8, 1.0 and 1.2 x nominal. The residual
is the peak-to-peak spring deflection x1 - x2 after the shaper has finished (unshaped: 1.0 at k = 1).
"""

from __future__ import annotations

import numpy as np

from .. import _core, shaping, sim
from ..plants import TwoMass

NAME = "shaping"
SUMMARY = "ZV/ZVD/ZVDD/EI-shaped steps on the two-mass plant at 0.8/1.0/1.2 x nominal stiffness"

DT = 1e-3
SETTLE = 20.0  # s simulated after the longest shaper has finished
RATIOS = (0.8, 1.0, 1.2)


def designs(wn: float) -> dict:
    return {
        "none": shaping.custom([1.0], [0.0]),
        "zv": shaping.zv(wn),
        "zvd": shaping.zvd(wn),
        "zvdd": shaping.zvdd(wn),
        "ei": shaping.ei(wn, 0.0, 0.05),
    }


def simulate(shaper, ratio: float, dt: float = DT, t_end: float | None = None):
    """(t, states, u) for a unit step through ``shaper`` on TwoMass(k=ratio)."""
    nominal = TwoMass()
    if t_end is None:
        t_end = designs(nominal.wn)["zvdd"].duration + SETTLE
    n = int(round(t_end / dt))
    u = _core.ImpulseShaper(shaper, dt).run(np.ones(n))
    states = sim.run_linear(TwoMass(k=ratio), u, dt)
    return sim.time_vector(n + 1, dt), states, u


def run() -> dict:
    wn = TwoMass().wn
    cases = []
    for name, shaper in designs(wn).items():
        for ratio in RATIOS:
            t, states, _ = simulate(shaper, ratio)
            after = t >= shaper.duration + 2 * DT  # the split last impulse lands one sample late
            cases.append(
                {
                    "shaper": name,
                    "stiffness_ratio": ratio,
                    "residual": sim.peak_to_peak(TwoMass.deflection(states[after])),
                    "duration": shaper.duration,
                }
            )
    return {"demo": NAME, "dt": DT, "wn": wn, "cases": cases}


def report(metrics: dict) -> str:
    lines = [f"{'shaper':8s} {'k/k0':>6s} {'residual':>12s} {'duration s':>11s}"]
    for c in metrics["cases"]:
        lines.append(f"{c['shaper']:8s} {c['stiffness_ratio']:6.2f} {c['residual']:12.3e} {c['duration']:11.3f}")
    return "\n".join(lines)


def plot(metrics: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    wn = metrics["wn"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7))
    for name, shaper in designs(wn).items():
        t, states, _ = simulate(shaper, 1.0, t_end=15.0)
        ax1.plot(t, TwoMass.deflection(states), label=name)
        r = np.linspace(0.5, 1.5, 501)
        ax2.plot(r, shaping.residual_vibration(shaper, r * wn, 0.0), label=name)
    ax1.set(xlabel="t [s]", ylabel="x1 - x2 [m]", title="unit step, nominal stiffness")
    ax2.set(xlabel="wn / wn0", ylabel="residual vibration", ylim=(0, 1.05))
    for ax in (ax1, ax2):
        ax.grid(True)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
