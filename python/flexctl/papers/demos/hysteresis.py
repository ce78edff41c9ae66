"""Open-loop linearisation of the PZT hysteresis by the CNIA (Xu & Meckl, the STM scanner paper, Fig. 2).

Set-up (choices the paper leaves open are stated here)
------------------------------------------------------
* Ground truth: :func:`flexctl.hysteresis.pzt_everett` (a Gaussian Preisach density over the [-50, 50] V
  drive range, output span +-50 V equivalent, 64-node table), the hysteresis of :class:`flexctl.papers.plants.PZT`.
* Identification: FORCs of the truth from 32 reversal points ``alpha`` (the nodes of a 33-point grid above
  ``u_min``) with 16 points ``beta`` each, fitted on a 32-node grid with non-negative cell masses
  (:func:`flexctl.hysteresis.fit_forc`). ``identification_error`` is the relative RMS of the fitted model
  against the truth on 20 held-out random reversal histories (the project's seeded generator).
* Fig. 2: the desired output ``f_d`` is a triangle wave about 0 with amplitude 48 V decaying by 0.75 per period,
  6 periods of 400 samples. Without compensation ``f_d`` drives the identified model ``Gamma`` directly (input
  and output share units and range); with compensation the CNIA (``eps`` = 0.2 % of the input range, the
  paper's threshold: 0.2 V) computes ``u = Gamma^-1(f_d)`` step by step and commits it. As in the
  paper's open-loop simulation, the CNIA inverts the same identified model it drives.

Metrics
-------
``max_inverse_error`` = ``max |Gamma(Gamma^-1(f_d)) - f_d|`` (<= ``eps``), ``eps`` (V), ``hysteresis_width`` and
``compensated_width``: the widest vertical gap between an ascending branch and the following descending branch of
the output against ``f_d`` (:func:`flexctl.hysteresis.loop_width`), without and with the CNIA (the latter is at
most ``2 eps``); ``iterations_mean`` / ``iterations_max``: trial evaluations per CNIA step; ``identification_error``.
The compiled ``flexctl._core.Preisach`` / ``Cnia`` are used when built, else the reference.
"""

from __future__ import annotations

import numpy as np

from ... import _testing
from ... import plot as fplot
from ... import hysteresis as hy

NAME = "hysteresis"
SUMMARY = "CNIA linearisation of the PZT Preisach hysteresis (Fig. 2) with FORC identification"

#: The paper's CNIA threshold: 0.2 % of the input range.
EPS_FRACTION = 0.002
AMPLITUDE, PERIODS, SAMPLES, DECAY = 48.0, 6, 400, 0.75
TRUTH_GRID, FIT_GRID, N_ALPHA, N_BETA, N_HELD_OUT = 64, 32, 32, 16, 20


def identified():
    """(truth model, identified model, identification error)."""
    e, lo, hi = hy.pzt_everett(TRUTH_GRID)
    truth = hy.preisach_model(e, lo, hi)
    alphas = np.linspace(lo, hi, N_ALPHA + 1)[1:]
    forc = hy.forc_experiment(truth, alphas, lo, hi, N_BETA)
    fitted = hy.preisach_model(hy.fit_forc(forc, FIT_GRID), lo, hi)
    held_out = hy.random_histories(_testing.rng(), N_HELD_OUT, lo, hi)
    return truth, fitted, hy.identification_error(truth, fitted, held_out)


def simulate(model):
    """(f_d, y without compensation, u from the CNIA, y with it, iterations per step, tolerance)."""
    f_d = hy.decaying_triangle(AMPLITUDE, PERIODS, SAMPLES, DECAY)
    model.reset()
    y_raw = np.asarray(model.run(f_d), dtype=np.float64)
    model.reset()
    inv = hy.cnia(model, eps=EPS_FRACTION * (hy.PZT_U_MAX - hy.PZT_U_MIN))
    u = np.empty(f_d.size)
    y = np.empty(f_d.size)
    its = np.empty(f_d.size, dtype=int)
    for k, f in enumerate(f_d):
        u[k] = inv.step(float(f))
        y[k] = model.output
        its[k] = inv.iterations
    return f_d, y_raw, u, y, its, float(inv.tolerance)


def run() -> dict:
    _, fitted, ident = identified()
    f_d, y_raw, _, y, its, tol = simulate(fitted)
    return {
        "demo": NAME,
        "max_inverse_error": float(np.max(np.abs(y - f_d))),
        "eps": tol,
        "hysteresis_width": hy.loop_width(f_d, y_raw),
        "compensated_width": hy.loop_width(f_d, y),
        "iterations_mean": float(np.mean(its)),
        "iterations_max": int(np.max(its)),
        "identification_error": ident,
    }


def report(metrics: dict) -> str:
    m = metrics
    return "\n".join([
        f"max |Gamma(Gamma^-1(f_d)) - f_d| = {m['max_inverse_error']:.4f} V (eps = {m['eps']:.4f} V)",
        f"loop width: {m['hysteresis_width']:.3f} V uncompensated, {m['compensated_width']:.4f} V with CNIA",
        f"CNIA iterations per step: mean {m['iterations_mean']:.2f}, max {m['iterations_max']}",
        f"identification error (relative RMS, held-out histories): {m['identification_error']:.2e}",
    ])


def plot(metrics: dict, path: str) -> None:
    _, fitted, _ = identified()
    f_d, y_raw, u, y, _, _ = simulate(fitted)
    fig, (ax1, ax2) = fplot.figure(1, 2, size=(12, 5))
    fplot.hysteresis_loop(f_d, {f"without compensation (width {metrics['hysteresis_width']:.2f} V)": y_raw,
                                f"with CNIA (width {metrics['compensated_width']:.3f} V)": y},
                          xlabel="desired output f_d [V]", ylabel="hysteresis output u_c [V]",
                          title="linearisation of the hysteresis (Xu & Meckl Fig. 2)", ax=ax1)
    fplot.responses(np.arange(f_d.size), {"f_d": f_d, "u = Gamma^-1(f_d)": u}, lw=0.8, xlabel="sample",
                    ylabel="V", title="the decaying triangle and the CNIA input", ax=ax2)
    fplot.save(fig, path)
