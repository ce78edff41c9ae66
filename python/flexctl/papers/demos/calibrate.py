"""Measure -> modes -> shaper on a synthetic two-mode machine.

The machine: a unit step excites two lightly damped modes, 4 Hz (zeta 0.02, 60 % of the step) and 11 Hz
(zeta 0.01, 40 %), ``y(t) = 1 - sum_i c_i exp(-zeta_i wn_i t) (cos wd_i t + zeta_i / sqrt(1 - zeta_i^2) sin wd_i t)``,
sampled at 1 kHz for 4 s with white measurement noise of 2 % of the step (seeded). The modes are identified from
that record (flexctl.identify.modes), the shapers ranked for a +/-10 % frequency uncertainty
(flexctl.shaping.recommend), and the suggestion checked on the true machine: its worst residual vibration over
+/-10 % of both true frequencies, and the peak-to-peak vibration of a shaped step simulated (by superposing the
true step response at each tap of the runtime shaper) with both frequencies 0.9, 1.0 and 1.1 x nominal.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _core, _testing, identify, recommend, shaping

NAME = "calibrate"
SUMMARY = "identify a noisy two-mode machine's modes from a step response and let recommend() pick the shaper"

DT = 1e-3
DURATION = 4.0
NOISE = 0.02
BAND = 0.1
#: (f Hz, zeta, share of the step) of the true machine.
TRUE_MODES = ((4.0, 0.02, 0.6), (11.0, 0.01, 0.4))
RATIOS = (0.9, 1.0, 1.1)


def step_response(t: np.ndarray, ratio: float = 1.0) -> np.ndarray:
    """The true machine's unit step response, both frequencies scaled by ``ratio``."""
    y = np.ones_like(t)
    for f, zeta, c in TRUE_MODES:
        wn = 2 * math.pi * f * ratio
        root = math.sqrt(1 - zeta * zeta)
        wd = wn * root
        y -= c * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / root * np.sin(wd * t))
    return np.where(t >= 0.0, y, 0.0)


def measurement(seed: int = _testing.SEED) -> np.ndarray:
    t = np.arange(int(round(DURATION / DT))) * DT
    return step_response(t) + NOISE * _testing.rng(seed).standard_normal(t.size)


def shaped_vibration(shaper: shaping.Shaper, ratio: float) -> float:
    """Peak-to-peak of the true machine's shaped step after the runtime shaper's last tap (unshaped: 'none')."""
    delays, weights = _core.ImpulseShaper(shaper, DT).taps
    t = np.arange(int(round((shaper.duration + 3.0) / DT))) * DT
    y = sum(w * step_response(t - d * DT, ratio) for d, w in zip(delays, weights))
    after = t >= (max(delays) + 1) * DT
    return float(np.ptp(y[after]))


def run() -> dict:
    y = measurement()
    found = identify.modes(y, DT)
    ranking = shaping.recommend(found, DT, band=BAND)
    best = ranking.best
    true = [(2 * math.pi * f, z) for f, z, _ in TRUE_MODES]
    grid = np.linspace(1 - BAND, 1 + BAND, 401)
    realised = recommend.realised(best.shaper, DT)
    true_residual = max(float(np.max(shaping.residual_vibration(realised, wn * grid, z))) for wn, z in true)
    errors = []
    for f, _, _ in TRUE_MODES:
        nearest = min(found, key=lambda m: abs(m.f_hz - f))
        errors.append(abs(nearest.f_hz - f) / f)
    unshaped = shaping.custom([1.0], [0.0])
    sims = [{"ratio": r, "unshaped": shaped_vibration(unshaped, r), "shaped": shaped_vibration(best.shaper, r)}
            for r in RATIOS]
    return {
        "demo": NAME,
        "dt": DT,
        "band": BAND,
        "true_modes": [{"f_hz": f, "zeta": z} for f, z, _ in TRUE_MODES],
        "modes": [{"f_hz": m.f_hz, "zeta": m.zeta, "amplitude": m.amplitude} for m in found],
        "fit_nrmse": found.nrmse,
        "frequency_errors": errors,
        "ranking": [{"name": r.name, "residual": r.residual, "duration": r.duration} for r in ranking],
        "suggested": best.name,
        "suggested_amplitudes": best.shaper.amplitudes.tolist(),
        "suggested_times": best.shaper.times.tolist(),
        "true_band_residual": true_residual,
        "simulated": sims,
    }


def report(metrics: dict) -> str:
    lines = ["true      identified        error"]
    for tm, err in zip(metrics["true_modes"], metrics["frequency_errors"]):
        m = min(metrics["modes"], key=lambda q: abs(q["f_hz"] - tm["f_hz"]))
        lines.append(f"{tm['f_hz']:6.4g} Hz {m['f_hz']:8.6g} Hz z={m['zeta']:.4g} {100 * err:7.3g} %")
    lines.append(f"fit nrmse {metrics['fit_nrmse']:.3g}; ranking (best 5 of {len(metrics['ranking'])}):")
    for r in metrics["ranking"][:5]:
        lines.append(f"  {r['name']:10s} {100 * r['residual']:6.2f} %  {r['duration']:.6g} s")
    lines.append(f"suggested shaper: {metrics['suggested']}: worst residual on the true machine over "
                 f"+/-{100 * metrics['band']:g} %: {100 * metrics['true_band_residual']:.2f} %")
    for s in metrics["simulated"]:
        lines.append(f"  frequencies x{s['ratio']:.1f}: shaped step p2p {s['shaped']:.4g} (unshaped {s['unshaped']:.4g})")
    return "\n".join(lines)


def plot(metrics: dict, path: str) -> None:
    found = identify.modes(measurement(), DT)
    ranking = recommend.recommend(found, DT, band=BAND)
    recommend.plot(ranking, path, y=measurement(), dt=DT)
