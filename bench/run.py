"""Control-step latency of every controller: native C++, flexctl._core (single call and batch) and
the plain-Python reference, plus peers (scipy.signal.lfilter for the shaper).

    python bench/run.py [--json FILE] [--quick]

The native numbers come from bench/bench.cpp (built here with the cmake of this environment);
instructions per step from valgrind's callgrind when valgrind is installed (exact, repeatable).
Inputs come from flexctl.testing's seeded randomizer (the C++ side from cpp/tests/support/random.hpp).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
from scipy import signal

from flexctl import _core, _devtools, reference, testing

ROOT = Path(__file__).resolve().parents[1]


def native(build: Path, rounds: int) -> dict:
    _devtools.cmake_build(ROOT / "bench", build)
    exe = build / "bench_flexctl"
    out = subprocess.run([str(exe), str(rounds)], check=True, stdout=subprocess.PIPE, text=True).stdout
    rows = {r["name"]: r for r in (json.loads(line) for line in out.splitlines() if line.startswith("{"))}
    if shutil.which("valgrind"):
        for name in rows:
            rows[name]["instructions"] = callgrind(exe, name)
    return rows


def callgrind(exe: Path, name: str, steps: int = 2000) -> float | None:
    """Instructions per step of step_NAME (the whole noinline wrapper: one step() and the input fetch)."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "cg.out"
        proc = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                               f"--toggle-collect=step_{name}", str(exe), "--callgrind", name, str(steps)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        m = re.search(r"Collected\s*:\s*(\d+)", proc.stderr)
        return int(m.group(1)) / steps if m else None


def per_call_ns(fn, number: int) -> float:
    """Best of 5 repeats of `number` calls, ns per call."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e9


def shaper_entry(gen, quick: bool) -> tuple[dict, dict]:
    from flexctl import shaping

    dt = 1e-3
    shaper = shaping.custom([0.25, 0.5, 0.25], [0.0, 0.2503, 0.5006])  # same as bench.cpp
    x = testing.random_signal(gen, 20_000 if quick else 200_000)
    core = _core.ImpulseShaper(shaper, dt)
    ref = reference.ImpulseShaper(shaper, dt)
    batch = per_call_ns(lambda: core.run(x), 1) / x.size
    single = per_call_ns(lambda: core.step(0.3), 20_000)
    ref_ns = per_call_ns(lambda: ref.step(0.3), 2_000)
    # Peer: the same taps as a dense FIR through scipy.signal.lfilter
    d, w = core.taps
    b = np.zeros(d[-1] + 1)
    b[d] = w
    peer = per_call_ns(lambda: signal.lfilter(b, [1.0], x), 1) / x.size
    return ({"name": "impulse_shaper", "python_ns": single, "batch_ns": batch, "reference_ns": ref_ns},
            {"name": "scipy.signal.lfilter", "ours": "impulse_shaper", "peer_ns": peer, "ours_ns": batch})


def smcpe_entry(gen, name: str, m: int, n: int, quick: bool) -> dict:
    if m == 1:
        args = dict(dt=1e-3, surface=[1.0, 3.0, 3.0], P=1.0, k=0.5, eps=0.1, B=1.0, u_min=-1.0, u_max=1.0)
    else:
        args = dict(dt=1e-3, surface=np.full((3, 1), 30.0), P=10.0, k=[1.0, 2.0, 3.0], eps=0.05,
                    B=[[2.0, 0.1, 0.0], [0.1, 1.5, 0.2], [0.0, 0.2, 1.0]], u_min=-1.0, u_max=1.0)
    core = _core.Smcpe(**args)
    ref = reference.Smcpe(**args)
    t = 20_000 if quick else 200_000
    X = 0.1 * gen.normal(size=(t, m, n))
    XD = 0.1 * gen.normal(size=(t, m, n + 1))
    x1, xd1 = X[0], XD[0]
    return {"name": name, "python_ns": per_call_ns(lambda: core.step(x1, xd1), 20_000),
            "batch_ns": per_call_ns(lambda: core.run(X, XD), 1) / t,
            "reference_ns": per_call_ns(lambda: ref.step(x1, xd1), 2_000)}


def trajectory_entry(quick: bool) -> dict:
    from flexctl.trajectory import TimeOptimal

    core = _core.TimeOptimalTrajectory(1.0, 2.0, 1.0, gamma=20.0, dt=1e-3)
    ref = TimeOptimal(1.0, 2.0, 1.0, gamma=20.0)
    n = 20_000 if quick else 200_000
    t = np.arange(n) * 1e-3

    def batch():
        core.reset()
        core.run(n)

    return {"name": "time_optimal_trajectory", "python_ns": per_call_ns(core.step, 20_000),
            "batch_ns": per_call_ns(batch, 1) / n,
            "reference_ns": per_call_ns(lambda: ref.sample(t), 1) / n}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="write the results as JSON")
    ap.add_argument("--quick", action="store_true", help="fewer rounds (smoke run)")
    ap.add_argument("--build", metavar="DIR", help="build directory (default: a temporary one)")
    args = ap.parse_args(argv)

    gen = testing.rng()
    build = Path(args.build) if args.build else Path(tempfile.mkdtemp(prefix="flexctl-bench-"))
    nat = native(build, 200 if args.quick else 2000)
    rows, peers = [], []
    entry, peer = shaper_entry(gen, args.quick)
    rows.append(entry)
    peers.append(peer)
    rows.append(smcpe_entry(gen, "smcpe_1x4", 1, 4, args.quick))
    rows.append(smcpe_entry(gen, "smcpe_3x2", 3, 2, args.quick))
    rows.append(trajectory_entry(args.quick))
    results = []
    for r in rows:
        nr = nat.get(r["name"], {})
        results.append({"name": r["name"], "native_ns": nr.get("native_ns"), "native_worst_ns": nr.get("native_worst_ns"),
                        "instructions": nr.get("instructions"), "python_ns": r["python_ns"],
                        "batch_ns": r["batch_ns"], "reference_ns": r["reference_ns"], "sizeof": nr.get("sizeof")})
    for name, nr in nat.items():  # native-only entries (no binding/reference row above)
        if name not in {r["name"] for r in results}:
            results.append({"name": name, "native_ns": nr.get("native_ns"), "native_worst_ns": nr.get("native_worst_ns"),
                            "instructions": nr.get("instructions"), "python_ns": None, "batch_ns": None,
                            "reference_ns": None, "sizeof": nr.get("sizeof")})
    machine = {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
               "python": platform.python_version(), "numpy": np.__version__, "cpus": os.cpu_count()}
    report = {"machine": machine, "results": results, "peers": peers}

    fmt = lambda v, p=1: "-" if v is None else f"{v:.{p}f}"  # noqa: E731
    print(f"{'controller':22s} {'native ns':>10s} {'worst ns':>9s} {'instr':>7s} {'_core 1x ns':>11s} "
          f"{'batch ns':>9s} {'ref ns':>9s} {'sizeof':>7s}")
    for r in results:
        print(f"{r['name']:22s} {fmt(r['native_ns']):>10s} {fmt(r['native_worst_ns']):>9s} "
              f"{fmt(r['instructions'], 0):>7s} {fmt(r['python_ns']):>11s} {fmt(r['batch_ns']):>9s} "
              f"{fmt(r['reference_ns']):>9s} {r['sizeof'] or '-':>7}")
    for p in peers:
        print(f"peer {p['name']} vs {p['ours']}: {p['peer_ns']:.1f} ns/sample vs ours {p['ours_ns']:.1f} ns/sample")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
