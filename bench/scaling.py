"""Scaling tables of bench/run.py: the cost of the flexctl._core batch path (run(), ns per step) and,
for the shaper, the single step() call, against the size parameters the bindings offer. Every table is
{"title", "x", "columns", "rows"} with rows [x, value, ...]; run.py prints them, writes them into
bench/RESULTS.md and, with --plot DIR, draws one PNG per table.

Ranges (the bindings' own limits): Smcpe M = 1..3, N = 1..4 (the binding dispatches M <= 3, N <= 4);
ImpulseShaper 2..20 impulses (binding: up to 128); Preisach/Cnia memory 4..32 and grid 32..128 (binding:
G <= 128, memory <= 64); RepetitiveLearningSmc N = 10..400 shapes (binding: <= 512) and the kernel span
2/m; run() length 1..1e6 samples for the batch fixed cost (ImpulseShaper.run).
"""

from __future__ import annotations

import math

import numpy as np

from flexctl import _core


def _ns(per_call_ns, fn, samples: int) -> float:
    return per_call_ns(fn, 1) / samples


def smcpe(per_call_ns, gen, ops, quick: bool) -> dict:
    t = 2_000 if quick else 20_000
    rows = []
    for m in (1, 2, 3):
        for n in (1, 2, 3, 4):
            # the coefficients of (lambda + 1)^(N-1), lowest first: Hurwitz for every N
            surface = np.tile([float(math.comb(n - 1, k)) for k in range(n - 1)], (m, 1)).reshape(m, n - 1)
            core = _core.Smcpe(dt=1e-3, surface=surface, P=1.0, k=0.5, eps=0.1, B=np.eye(m), u_min=-1.0, u_max=1.0)
            X, XD = 0.1 * gen.normal(size=(t, m, n)), 0.1 * gen.normal(size=(t, m, n + 1))
            rows.append([f"{m}x{n}", ops(m, n), _ns(per_call_ns, lambda: core.run(X, XD), t)])
    return {"title": "Smcpe: axes M x order N", "x": "MxN", "columns": ["ops", "batch ns/step"], "rows": rows}


def shaper(per_call_ns, gen, ops, quick: bool) -> dict:
    n = 20_000 if quick else 200_000
    x = gen.normal(size=n)
    rows = []
    for k in (2, 3, 5, 8, 12, 16, 20):
        amplitudes = np.full(k, 1.0 / k)
        times = 0.0003 + 0.0253 * np.arange(k)  # every delay between samples: 2 taps per impulse
        core = _core.ImpulseShaper(amplitudes, times, 1e-3)
        taps = len(core.taps[0])
        rows.append([k, taps, ops(taps), per_call_ns(lambda: core.step(0.3), 20_000 if not quick else 5_000),
                     _ns(per_call_ns, lambda: core.run(x), n)])
    return {"title": "ImpulseShaper: impulses", "x": "impulses",
            "columns": ["taps", "ops", "step() ns", "run() ns/sample"], "rows": rows}


def hysteresis(per_call_ns, table, nested_inputs, quick: bool) -> list[dict]:
    n = 5_000 if quick else 50_000
    tables = []
    for title, pairs in (("memory", [(32, m) for m in (4, 8, 16, 32)]), ("grid", [(g, 16) for g in (32, 64, 96, 128)])):
        rows = []
        for g, depth in pairs:
            u = nested_inputs(n, depth)
            model = _core.Preisach(table(g), -1.0, 2.0, max_memory=depth)
            pre = _ns(per_call_ns, lambda: (model.reset(), model.run(u)), n)
            f = model.run(u)
            inv_model = _core.Preisach(table(g), -1.0, 2.0)
            inv = _core.Cnia(inv_model, rel_eps=0.002)
            cn = _ns(per_call_ns, lambda: (inv_model.reset(), inv.run(f)), n)
            rows.append([depth if title == "memory" else g, pre, cn])
        x = "memory (reversal depth, grid 32)" if title == "memory" else "grid G (memory 16)"
        tables.append({"title": f"Preisach / Cnia: {title}", "x": x,
                       "columns": ["Preisach.run ns/sample", "Cnia.run ns/sample (rel_eps 0.2 %)"], "rows": rows})
    return tables


def repetitive_learning(per_call_ns, gen, base: dict, quick: bool) -> list[dict]:
    t = 5_000 if quick else 20_000
    E, EDOT = 1e-3 * gen.normal(size=(t, 3)), 1e-2 * gen.normal(size=(t, 3))
    out = []
    for title, key, values in (("shapes N (span 1 s)", "n_shapes", (10, 50, 100, 200, 400)),
                               ("kernel span 2/m s (N = 100)", "kernel_slope", (8.0, 4.0, 2.0, 1.0, 0.5))):
        rows = []
        for v in values:
            core = _core.RepetitiveLearningSmc(**{**base, key: v})
            label = v if key == "n_shapes" else f"{2.0 / v:g}"
            rows.append([label, core.support_points, _ns(per_call_ns, lambda: core.run(E, EDOT), t)])
        out.append({"title": f"RepetitiveLearningSmc (3 axes): {title}", "x": key if key == "n_shapes" else "span s",
                    "columns": ["support points", "batch ns/step"], "rows": rows})
    return out


def run_length(per_call_ns, gen, quick: bool) -> dict:
    core = _core.ImpulseShaper([0.25, 0.5, 0.25], [0.0, 0.2503, 0.5006], 1e-3)
    rows = []
    for n in (1, 10, 100, 1_000, 10_000, 100_000) + (() if quick else (1_000_000,)):
        x = gen.normal(size=n)
        call = per_call_ns(lambda: core.run(x), max(1, 20_000 // n) if n < 20_000 else 1)
        rows.append([n, call, call / n])
    return {"title": "run() length (ImpulseShaper ZVD): the batch fixed cost", "x": "samples",
            "columns": ["ns per call", "ns/sample"], "rows": rows}
