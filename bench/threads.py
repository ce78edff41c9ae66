#!/usr/bin/env python3
"""Threads scale: ``_core``'s batch runs release the GIL, so a sweep on threads runs them in parallel.

A fixed amount of work (``--tasks`` independent runs, each on its own controller object) is spread over 1, 2, ...
threads (up to the CPU count, at least 2) through :func:`flexctl.sweep.evaluate` with ``n_jobs``; the wall time
of each and the speed-up over one thread are printed (``--json``: one JSON object on stdout). Every parallel table
is checked to be bitwise the serial one. Workloads:

* ``impulse_shaper``: ``ImpulseShaper.run`` of a ZVD shaper over a long command;
* ``smcpe_loop``: ``Smcpe.run_linear_plant``, the two-mass closed loop of Jalili & Olgac (1998) in C++, at a
  different stiffness per task (a stiffness sweep);
* ``python_loop``: the control, a pure-Python loop that holds the GIL (threads cannot speed it up).

On a loaded machine the speed-up is bounded by the idle cores, not by the GIL: compare with ``os.cpu_count()``
and the load average that are printed with the table (with Linux's autogroup scheduling, the threads of one
session share that session's CPU share, so other busy sessions cap the speed-up whatever the thread count). ``cpu/wall`` (the process's CPU seconds per wall second)
shows the concurrency even then: a thread holding the GIL keeps it at or below 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from flexctl import _core, _testing, shaping, sweep
from flexctl.papers.demos import two_mass as tm
from flexctl.papers.plants import TwoMass  # noqa: E402


def shaper_task(n: int):
    signal = _testing.random_signal(_testing.rng(), n)

    def run(i: int) -> np.ndarray:
        # three modes convolved: 27 taps per sample, so the run is arithmetic rather than memory traffic
        s = shaping.convolve(shaping.zvd(2.0 + 0.1 * i), shaping.zvd(7.0), shaping.zvd(13.0))
        return _core.ImpulseShaper(s, 1e-3).run(signal)

    return run


def python_task(n: int):
    """The control: the same kind of loop in pure Python holds the GIL, so threads cannot speed it up."""

    def run(i: int) -> float:
        acc, a = 0.0, 0.5 + 0.01 * i
        for k in range(n):
            acc = a * acc + (k & 7)
        return acc

    return run


def smcpe_task(n: int):
    xd = tm.reference("TO-SMCPE", None, n, tm.DT)
    c = TwoMass(tm.M1, tm.M2, tm.K_NOMINAL).measure(np.eye(4), tm.K_NOMINAL).T
    b = TwoMass(tm.M1, tm.M2, tm.K_NOMINAL).nominal_input_gain(tm.K_NOMINAL)

    def run(i: int) -> tuple:
        ad, bd = TwoMass(tm.M1, tm.M2, 0.5 + 0.1 * i).discretize(tm.DT)
        ctl = _core.Smcpe(tm.DT, list(tm.SURFACE), tm.P_GAIN, tm.K_SWITCH, tm.EPS, b, -tm.U_MAX, tm.U_MAX)
        return ctl.run_linear_plant(ad, bd, c, xd)

    return run


WORKLOADS = {"impulse_shaper": (shaper_task, 1_000_000), "smcpe_loop": (smcpe_task, 400_000),
             "python_loop": (python_task, 300_000)}


def _same(a, b) -> bool:
    """Bitwise equal results (arrays, tuples of arrays, floats)."""
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return np.asarray(a).tobytes() == np.asarray(b).tobytes()


def measure(task, tasks: int, threads: int, repeats: int, serial) -> dict:
    best, concurrency = float("inf"), 0.0
    identical = True
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = sweep.evaluate(task, range(tasks), n_jobs=threads, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if wall < best:
            best, concurrency = wall, cpu / wall
        identical = identical and all(_same(x, y) for x, y in zip(out, serial))
    return {"threads": threads, "seconds": best, "cpu_per_wall": concurrency, "identical": identical}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (a smoke test, not a measurement)")
    ap.add_argument("--tasks", type=int, default=None, help="independent runs per measurement (default 8, quick 4)")
    ap.add_argument("--threads", type=int, nargs="*", default=None,
                    help="thread counts to measure (default 1, 2, ... up to max(2, CPU count))")
    ap.add_argument("--repeats", type=int, default=None, help="best of this many (default 3, quick 1)")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout instead of the table")
    args = ap.parse_args(argv)
    tasks = args.tasks or (4 if args.quick else 8)
    repeats = args.repeats or (1 if args.quick else 3)
    threads = args.threads or list(range(1, max(2, os.cpu_count() or 1) + 1))
    runs = []
    for name, (make, n) in WORKLOADS.items():
        task = make(n // 20 if args.quick else n)
        serial = [task(i) for i in range(tasks)]
        base = None
        for k in threads:
            r = measure(task, tasks, k, repeats, serial)
            base = base or r["seconds"]
            r.update(workload=name, samples=n // 20 if args.quick else n, tasks=tasks, speedup=base / r["seconds"])
            runs.append(r)
    load = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    machine = {"cpu_count": os.cpu_count(), "load_average": load}
    if args.json:
        print(json.dumps({"machine": machine, "runs": runs}))
        return 0
    print(f"CPUs: {machine['cpu_count']}, load average: {machine['load_average']}")
    print(f"{'workload':<16s} {'threads':>7s} {'tasks':>5s} {'seconds':>9s} {'speed-up':>8s} {'cpu/wall':>8s}  "
          "identical")
    for r in runs:
        print(f"{r['workload']:<16s} {r['threads']:>7d} {r['tasks']:>5d} {r['seconds']:>9.3f} {r['speedup']:>8.2f} "
              f"{r['cpu_per_wall']:>8.2f}  {r['identical']}")
    print("speed-up: one thread's wall time over k threads'; cpu/wall: CPU seconds of the process per wall second,\n"
          "up to k when k threads run at once (python_loop holds the GIL: at most 1; the _core runs release it)")
    return 0 if all(r["identical"] for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
