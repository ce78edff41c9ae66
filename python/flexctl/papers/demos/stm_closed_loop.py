"""The STM scanner's closed loop (Xu & Meckl, the STM scanner paper, Fig. 8 and Fig. 9), run by the compiled core.

Set-up (choices the paper leaves open are stated here; :func:`flexctl.papers.stm.closed_loop` has the details)
--------------------------------------------------------------------------------------------------------
* Feedforward: the combined-robust scan profile (1st-order tracking section, 2nd-order return) designed for
  ``|u| <= 40 V``, so that the feedback keeps 10 V of the +-50 V range; played with the nominal design state
  ``x_ref`` by ``flexctl._core.CommandTable`` (rows ``[u_ff, x_ref]``, end "repeat": the scan line repeats with
  20 rest samples; the third cycle is measured).
* Feedback: ``flexctl._core.StateFeedback`` in observer form on the nominal ZOH model augmented with a ramp input
  disturbance ``(d, r)`` (integral action against the cancellation error and the gain change):
  ``K = [K_x, 1, 0]``, ``K_x`` by ``scipy.signal.place_poles`` at both modal frequencies with damping 0.4, the
  observer's six poles at (700 Hz, 0.7), (1200 Hz, 0.7), (300 Hz, 0.9); output clamped to +-50 V. Its output
  ``v`` is the desired hysteresis output; the CNIA (``flexctl._core.Cnia``, 0.2 % tolerance) inverts the
  *identified* Preisach model to the drive voltage.
* Plant: the true Preisach hysteresis (:func:`flexctl.hysteresis.pzt_everett`) and the linear part with both mode
  frequencies +10 % (zero pair and K fixed, as in the open-loop tests).
* Cancellation error (legible as "0.1" in the paper): the identified model is the truth's Gaussian density with the coercive
  field 10 % smaller (the loop 10 % narrower), so ``H(H_id^-1(v)) - v`` is about 10 % of the loop width.

Published numbers (JSON)
------------------------
``scan_error_um``: the largest ``|y - y_d|`` over the active scan samples (``y_d`` the design output; seed: 0.07 um);
``transition_peak_um``: the same over the acceleration, return and rest samples.
"""

from __future__ import annotations

import numpy as np

from .. import stm
from ... import plot as fplot

NAME = "stm-closed-loop"
SUMMARY = "Fig. 8 closed loop on the PZT: shaped feedforward, pole placement + observer, CNIA (_core)"


def simulate() -> dict:
    return stm.closed_loop(impl="core")


def run() -> dict:
    scan, peak = stm.closed_loop_errors(simulate())
    return {"scan_error_um": scan, "transition_peak_um": peak}


def report(metrics: dict) -> str:
    return (f"tracking error in the active scan region: {metrics['scan_error_um']:.3f} um (paper: 0.07 um)\n"
            f"peak error in the transitions: {metrics['transition_peak_um']:.3f} um")


def plot(metrics: dict, path: str) -> None:
    r = simulate()
    t = 1e3 * r["dt"] * np.arange(r["y"].size)
    fig, (ax1, ax2) = fplot.figure(2, 1, size=(10, 7), sharex=True)
    fplot.responses(t, {"design output y_d": r["y_d"],
                        "closed loop y (+10 % frequencies, 10 % cancellation error)": r["y"]},
                    lw=0.8, xlabel=None, ylabel="y [um]", title="STM closed loop (Xu & Meckl Fig. 8 / Fig. 9)",
                    ax=ax1)
    err = r["y"] - r["y_d"]
    scan = f"active scan region (max {metrics['scan_error_um']:.3f} um)"
    fplot.responses(None, {"tracking error": (t, err), scan: (t[r["scan"]], err[r["scan"]])},
                    styles={scan: {"lw": 1.5}}, lw=0.8, xlabel="time [ms]", ylabel="y - y_d [um]", ax=ax2)
    fplot.save(fig, path)
