"""Robust time-optimal STM scan profiles on the PZT scanner: Table II and Fig. 7 of Xu & Meckl (the STM scanner paper).

Set-up (choices the paper leaves open are stated here; :mod:`flexctl.papers.stm` has the details)
-----------------------------------------------------------------------------------------
* Plant: the linear part of :class:`flexctl.papers.plants.PZT` (Table I, eq. 1) at ``dt = 0.2 ms`` (exact ZOH).
* Scan: ``v_d = 1e3 um/s`` (legible as "10°", read as 10^3), scan length ``D = 5 um`` (25 samples) and actuator
  limit ``|u| <= 50 V``: neither legible in the paper; with them the cycle times, the ordering and the magnitudes of
  Table II come out closest (10 um or 20 V make the scan infeasible; 2 um or 100 V fit the cycle times worse).
  Velocity tolerance 0.1 um/s.
* Each profile: the fastest cycle (acceleration, scan at ``v_d``, return to rest at 0) with the eq. 18 search
  solved jointly for ``u_T`` under ``y(T) >= 0`` (Fig. 7's axis), ties broken as :mod:`flexctl.papers.stm` states.
  Orders (tracking section / return): non-robust 0/0, 1st-order 1/1, 2nd-order 2/2, combined 1/2.
* ``e_t``: the largest deviation over the scan samples from the perturbed plant's own steady-state ramp;
  ``e_r``: the largest ``|y|`` after the return; both the worst over both mode frequencies scaled by
  0.9 .. 1.1 (21 points; zero pair and K fixed).
* Time-energy optimum (eq. 19, Fig. 7): the 1st-order profile's acceleration and scan, with the return redesigned
  as ``min 1/2 U'U`` over ``k_r = 18, 20, 22`` samples (1st-order robust). ``peak_oscillation_um`` is the largest
  reversal of the descent (from the return's peak to rest, the largest ``y(k2) - y(k1)`` with ``k2 > k1``): a
  monotone return has none, the time-optimal one swings back up (Fig. 5, Fig. 7).

Published numbers (JSON)
------------------------
``{"rows": [{"profile", "cycle_ms", "e_t_um", "e_r_um", "seed_cycle_ms", "seed_e_t_um", "seed_e_r_um"}, ...],
"energy": [{"k_r", "peak_oscillation_um"}, ...]}``; ``seed_*`` are the paper's Table II values.
"""

from __future__ import annotations

import numpy as np

from .. import stm
from ... import plot as fplot

NAME = "stm-scan"
SUMMARY = "robust time-optimal STM scan profiles on the PZT (Table II) and the time-energy family (Fig. 7)"

#: Table II of the paper: cycle time (ms), e_t (um), e_r (um).
SEED = {"non-robust": (8.4, 0.18, 1.37), "1st-order": (10.4, 0.025, 0.25), "2nd-order": (14.8, 0.006, 0.04),
        "combined": (13.4, 0.025, 0.04)}
K_R = (18, 20, 22)


def profiles() -> dict:
    return {name: stm.scan_profile(o1, o2) for name, (o1, o2) in stm.PROFILES.items()}


def energy_profiles() -> dict:
    return {k: stm.scan_profile(1, 1, return_steps=k) for k in K_R}


def peak_oscillation(profile) -> float:
    y = stm.simulate(profile.u, 1.0, tail=0, dt=profile.dt)[profile.n1 + profile.ns:]
    y = y[int(np.argmax(y)):]  # the descent from the return's peak to rest
    return float(np.max(y - np.minimum.accumulate(y)))


def run() -> dict:
    rows = []
    for name, p in profiles().items():
        e_t, e_r = stm.worst_errors(p)
        c, t, r = SEED[name]
        rows.append({"profile": name, "cycle_ms": round(p.cycle_ms, 6), "e_t_um": e_t, "e_r_um": e_r,
                     "seed_cycle_ms": c, "seed_e_t_um": t, "seed_e_r_um": r})
    energy = [{"k_r": k, "peak_oscillation_um": peak_oscillation(p)} for k, p in energy_profiles().items()]
    return {"rows": rows, "energy": energy}


def report(metrics: dict) -> str:
    lines = [f"{'profile':<11} {'cycle ms':>9} {'(seed)':>7} {'e_t um':>8} {'(seed)':>7} {'e_r um':>8} {'(seed)':>7}"]
    for r in metrics["rows"]:
        lines.append(f"{r['profile']:<11} {r['cycle_ms']:9.1f} {r['seed_cycle_ms']:7.1f} {r['e_t_um']:8.4f} "
                     f"{r['seed_e_t_um']:7.3f} {r['e_r_um']:8.3f} {r['seed_e_r_um']:7.2f}")
    lines.append("time-energy-optimal return (1st-order robust): " + ", ".join(
        f"k_r = {e['k_r']}: peak oscillation {e['peak_oscillation_um']:.2f} um" for e in metrics["energy"]))
    return "\n".join(lines)


def plot(metrics: dict, path: str) -> None:
    fig, axes = fplot.figure(2, 2, size=(12, 8))
    ps = profiles()
    t = lambda n: 1e3 * stm.DT * np.arange(n)  # noqa: E731

    def outputs(runs: dict, tail: int) -> dict:
        """label -> (input, frequency scale) to label -> (t, simulated output)."""
        ys = {label: stm.simulate(u, s, tail=tail) for label, (u, s) in runs.items()}
        return {label: (t(y.size), y) for label, y in ys.items()}

    ms = "time [ms]"
    fplot.responses(None, {name: (t(p.n), p.u) for name, p in ps.items()}, step=True, lw=0.8, xlabel=ms,
                    ylabel="input u [V]", title="time-optimal scan inputs (|u| <= 50 V)", ax=axes[0, 0])
    fplot.responses(None, outputs({name: (p.u, 1.0) for name, p in ps.items()}, 40), lw=0.8, xlabel=ms,
                    ylabel="y [um]", title="nominal outputs (scan at 1e3 um/s over 5 um)", ax=axes[0, 1])
    robust = {f"frequencies x {s:.1f}": (ps["1st-order"].u, s) for s in (0.9, 1.0, 1.1)}
    fplot.responses(None, outputs(robust, 40), lw=0.8, xlabel=ms, ylabel="y [um]",
                    title="1st-order robust profile, perturbed plants", ax=axes[1, 0])
    returns = {f"k_r = {k}": (q.u, 1.0) for k, q in energy_profiles().items()}
    fplot.responses(None, outputs(returns, 20), lw=0.8, xlabel=ms, ylabel="y [um]",
                    title="time-energy-optimal returns (Fig. 7)", ax=axes[1, 1])
    fplot.save(fig, path)
