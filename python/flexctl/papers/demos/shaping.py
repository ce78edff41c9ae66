"""Shaped steps on the two-mass plant (Jalili & Olgac (1998) eq. 27) under stiffness error.

A unit force step on body 1, unshaped and through ZV, ZVD, ZVDD and EI designed for the nominal
k = 1 (wn = sqrt 2 rad/s, undamped), run through the C++ shaper at dt = 1 ms (split delays) into the
exact ZOH discretisation of the plant with the true stiffness 0.8, 1.0 and 1.2 x nominal. The residual
is the peak-to-peak spring deflection x1 - x2 after the shaper has finished (unshaped: 1.0 at k = 1).
"""

from __future__ import annotations

import numpy as np

from ... import _core, shaping, sim
from ... import plot as fplot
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
    wn = metrics["wn"]
    fig, (ax1, ax2) = fplot.figure(2, 1, size=(8, 7))
    steps = {name: simulate(shaper, 1.0, t_end=15.0) for name, shaper in designs(wn).items()}
    fplot.responses(None, {name: (t, TwoMass.deflection(states)) for name, (t, states, _) in steps.items()},
                    ax=ax1, ylabel="x1 - x2 [m]", title="unit step, nominal stiffness")
    fplot.residual_vibration(designs(wn), wn, ax=ax2,
                             title="residual vibration vs true frequency; shaded: 5 % insensitivity band")
    fplot.save(fig, path)
