"""Control-step latency of every controller: native C++, flexctl._core (single call and batch) and
the plain-Python reference, plus peers (scipy.signal.lfilter for the shaper, ruckig for the trajectory).

    python bench/run.py [--json FILE] [--quick]

Rows are named after the class in snake_case plus the shape: impulse_shaper_zvd (ZVD, split delays,
5 taps), impulse_shaper_5split (five impulses at fractional delays, 10 taps), smcpe_1x4, smcpe_3x2,
mirror_descent_ism_3 (l1 loss, exact Sign, N = 3), time_optimal_trajectory, repetitive_learning_smc_3x100 (3 axes,
N = 100 hats, span 1 s at dt = 1 ms, alpha = 5, T = 10 s: 199 grid points in the trapezoid's support), preisach_gG_mM (apply() on a G x G
table along nested reversals, memory up to M) and cnia_gG_mM (one CNIA inversion at rel_eps 0.2 %, memory up to
M), state_feedback_4 (nx = 4, nu = ny = 1, observer form) and command_table_5 (4096 rows of width 5, repeat). The native numbers come from bench/bench.cpp (built here with the cmake of this environment). With valgrind
installed, callgrind gives exact, repeatable counts per step(): `instructions` (Ir), `mispredicts` (conditional +
indirect branch mispredictions, Bcm + Bim, of callgrind's branch simulator, --branch-sim=yes) and, for the
shapers, `batch_instructions` (Ir per sample inside run()). Inputs come from flexctl._testing's seeded
randomizer (the C++ side from
cpp/tests/support/random.hpp). The ruckig peer is optional (pip install ruckig): without it a note is
printed and the peer is left out.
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

from flexctl import _core, _devtools, reference

try:  # the seeded randomizer (flexctl._testing; flexctl.testing in older trees)
    from flexctl import _testing as testing
except ImportError:  # pragma: no cover
    from flexctl import testing

ROOT = Path(__file__).resolve().parents[1]


def native(build: Path, rounds: int) -> dict:
    _devtools.cmake_build(ROOT / "bench", build)
    exe = build / "bench_flexctl"
    out = subprocess.run([str(exe), str(rounds)], check=True, stdout=subprocess.PIPE, text=True).stdout
    rows = {r["name"]: r for r in (json.loads(line) for line in out.splitlines() if line.startswith("{"))}
    for name, row in rows.items():
        row["instructions"] = row["mispredicts"] = row["batch_instructions"] = None
        if shutil.which("valgrind"):
            counts = callgrind(exe, name, "step")
            if counts:
                row["instructions"] = counts["Ir"]
                row["mispredicts"] = counts["Bcm"] + counts["Bim"]
            if name.startswith("impulse_shaper"):
                batch = callgrind(exe, name, "batch")
                row["batch_instructions"] = batch["Ir"] if batch else None
    return rows


def callgrind(exe: Path, name: str, kind: str = "step", samples: int = 16384) -> dict | None:
    """Events per sample of step_NAME (one step() and the input fetch: the whole noinline wrapper) or,
    kind "batch", of batch_NAME (run() over 1024 samples per call): Ir, Bc, Bcm, Bi, Bim."""
    flag = "--callgrind" if kind == "step" else "--callgrind-batch"
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "cg.out"
        proc = subprocess.run(["valgrind", "--tool=callgrind", "--branch-sim=yes", f"--callgrind-out-file={out}",
                               f"--toggle-collect={kind}_{name}", str(exe), flag, name, str(samples)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        ev = re.search(r"Events\s*:\s*([A-Za-z ]+)", proc.stderr)
        got = re.search(r"Collected\s*:\s*([\d ]+)", proc.stderr)
        if proc.returncode != 0 or not ev or not got:
            return None
        names = ev.group(1).split()
        values = [int(v) for v in got.group(1).split()]
        values += [0] * (len(names) - len(values))  # callgrind omits trailing zero counts
        counts = {k: v / samples for k, v in zip(names, values)}
        for k in ("Ir", "Bc", "Bcm", "Bi", "Bim"):
            counts.setdefault(k, 0.0)
        return counts


def per_call_ns(fn, number: int) -> float:
    """Best of 5 repeats of `number` calls, ns per call."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e9


# Shaper designs, the same as bench.cpp's: ZVD for a 2 Hz mode at 1 kHz with split delays (5 taps) and
# five impulses at fractional delays (10 taps).
SHAPERS = {
    "impulse_shaper_zvd": ([0.25, 0.5, 0.25], [0.0, 0.2503, 0.5006]),
    "impulse_shaper_5split": ([0.1, 0.2, 0.4, 0.2, 0.1], [0.0003, 0.1207, 0.2411, 0.3615, 0.4819]),
}


def shaper_entry(gen, name: str, quick: bool) -> tuple[dict, dict]:
    dt = 1e-3
    amplitudes, times = SHAPERS[name]
    x = testing.random_signal(gen, 20_000 if quick else 200_000)
    core = _core.ImpulseShaper(amplitudes, times, dt)
    ref = reference.ImpulseShaper(amplitudes, times, dt)
    batch = per_call_ns(lambda: core.run(x), 1) / x.size
    single = per_call_ns(lambda: core.step(0.3), 20_000)
    ref_ns = per_call_ns(lambda: ref.step(0.3), 2_000)
    # Peer: the same taps as a dense FIR through scipy.signal.lfilter
    d, w = core.taps
    b = np.zeros(d[-1] + 1)
    b[d] = w
    peer = per_call_ns(lambda: signal.lfilter(b, [1.0], x), 1) / x.size
    return ({"name": name, "python_ns": single, "batch_ns": batch, "reference_ns": ref_ns},
            {"name": "scipy.signal.lfilter", "ours": name, "peer_ns": peer, "ours_ns": batch})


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


# The same configuration as bench.cpp's mirror_descent_ism_3 (l1 loss, exact Sign).
MDISM = dict(dt=1e-3, radius=0.6, theta=0.1, c0=0.8, c1=0.1, c2=0.1, rho=0.2, u_min=-10.0, u_max=10.0, n=3)


def mirror_descent_entry(gen, quick: bool) -> dict:
    core = _core.MirrorDescentIsm(**MDISM)
    ref = reference.MirrorDescentIsm(**MDISM)
    t = 20_000 if quick else 200_000
    inp = [0.3 * gen.normal(size=(t, 3)) for _ in range(5)]
    one = [a[0] for a in inp]
    return {"name": "mirror_descent_ism_3", "python_ns": per_call_ns(lambda: core.step(*one), 20_000),
            "batch_ns": per_call_ns(lambda: core.run(*inp), 1) / t,
            "reference_ns": per_call_ns(lambda: ref.step(*one), 2_000)}


# The same configurations as bench.cpp's state_feedback_4 (nx = 4, nu = ny = 1, observer form) and command_table_5
# (4096 x 5, repeat).
SF4 = dict(A=[[0.9, 0.1, 0.0, 0.0], [-0.1, 0.9, 0.0, 0.0], [0.0, 0.0, 0.8, 0.2], [0.0, 0.0, -0.2, 0.8]],
           B=[0.0, 0.1, 0.0, 0.05], C=[1.0, 0.0, 1.0, 0.0], K=[0.5, 0.2, 0.3, 0.1], L=[0.3, 0.1, 0.2, 0.05],
           u_min=-1.0, u_max=1.0)


def state_feedback_entry(gen, quick: bool) -> dict:
    core, ref = _core.StateFeedback(**SF4), reference.StateFeedback(**SF4)
    t = 20_000 if quick else 200_000
    inp = [0.1 * gen.normal(size=(t, n)) for n in (1, 4, 1)]
    one = [a[0] for a in inp]
    return {"name": "state_feedback_4", "python_ns": per_call_ns(lambda: core.step(*one), 20_000),
            "batch_ns": per_call_ns(lambda: core.run(*inp), 1) / t,
            "reference_ns": per_call_ns(lambda: ref.step(*one), 2_000)}


def command_table_entry(gen, quick: bool) -> dict:
    table = gen.normal(size=(4096, 5))
    core, ref = _core.CommandTable(table, 2e-4, end="repeat"), reference.CommandTable(table, 2e-4, end="repeat")
    n = 20_000 if quick else 200_000
    return {"name": "command_table_5", "python_ns": per_call_ns(core.step, 20_000),
            "batch_ns": per_call_ns(lambda: core.run(n), 1) / n, "reference_ns": per_call_ns(ref.step, 2_000)}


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


# Preisach/CNIA rows, the same as bench.cpp's: E[i, j] = d + d^2, d = (i - j) / (G - 1) over [-1, 2]; inputs
# nested reversals of decaying amplitude (depth of them, then a restart that wipes the memory), 6 samples per
# branch; CNIA inverts the outputs of such a history (rel_eps = 0.2 %, memory capacity 64: no merge).
def preisach_table(g: int) -> np.ndarray:
    d = np.subtract.outer(np.arange(g), np.arange(g)).clip(0) / (g - 1)
    return d + d * d


def nested_inputs(n: int, depth: int) -> np.ndarray:
    k = np.arange(n)
    def extremum(b):
        amp = 1.45 * (1.0 - (b % depth) / (depth + 1))
        return 0.5 + np.where(b & 1, -amp, amp)
    a, b = extremum(k // 6), extremum(k // 6 + 1)
    return a + (b - a) * (k % 6 + 1) / 6.0


def preisach_entry(name: str, g: int, depth: int, quick: bool) -> dict:
    n = 20_000 if quick else 200_000
    u = nested_inputs(n, depth)
    core = _core.Preisach(preisach_table(g), -1.0, 2.0, max_memory=depth)
    ref = reference.Preisach(preisach_table(g), -1.0, 2.0, max_memory=depth)
    u1, u2 = float(u[2]), float(u[9])  # two points on the history: both calls change the state
    return {"name": name, "python_ns": per_call_ns(lambda: (core.apply(u1), core.apply(u2)), 10_000) / 2,
            "batch_ns": per_call_ns(lambda: core.run(u), 1) / n,
            "reference_ns": per_call_ns(lambda: (ref.apply(u1), ref.apply(u2)), 1_000) / 2}


def cnia_entry(name: str, g: int, depth: int, quick: bool) -> dict:
    n = 20_000 if quick else 200_000
    model = _core.Preisach(preisach_table(g), -1.0, 2.0)
    f = model.run(nested_inputs(n, depth))
    model.reset()
    core = _core.Cnia(model, rel_eps=0.002)
    ref = reference.Cnia(reference.Preisach(preisach_table(g), -1.0, 2.0), rel_eps=0.002)
    f1, f2 = float(f[2]), float(f[9])
    single = per_call_ns(lambda: (core.step(f1), core.step(f2)), 10_000) / 2
    model.reset()
    return {"name": name, "python_ns": single, "batch_ns": per_call_ns(lambda: core.run(f), 1) / n,
            "reference_ns": per_call_ns(lambda: (ref.step(f1), ref.step(f2)), 200) / 2}


# The learning controller of bench.cpp: the seed's gains and shape (3 axes, N = 100, m = 2, alpha = 5, T = 10 s).
RLSMC = dict(dt=1e-3, period=10.0, n_shapes=100, alpha=5, kernel_slope=2.0, Lambda=30.0, Gamma=30.0, Q=1.0,
             K=[100.0, 350.0, 380.0], K_L=[150.0, 850.0, 950.0], delta=0.01, u_min=-50.0, u_max=50.0)


def repetitive_learning_entry(gen, quick: bool) -> dict:
    core = _core.RepetitiveLearningSmc(**RLSMC)
    ref = reference.RepetitiveLearningSmc(**RLSMC)
    t = 20_000 if quick else 100_000
    E = 1e-3 * gen.normal(size=(t, 3))
    EDOT = 1e-2 * gen.normal(size=(t, 3))
    e1, ed1 = E[0], EDOT[0]
    return {"name": "repetitive_learning_smc_3x100", "python_ns": per_call_ns(lambda: core.step(e1, ed1), 20_000),
            "batch_ns": per_call_ns(lambda: core.run(E, EDOT), 1) / t,
            "reference_ns": per_call_ns(lambda: ref.step(e1, ed1), 500)}


# The trajectory of bench.cpp: D = 1, I = 2, |u| <= 1, gamma = 20 (a = u_max / (gamma I) = 1/40), no jerk limit.
TRAJ = dict(distance=1.0, inertia=2.0, u_max=1.0, gamma=20.0)


def ruckig_peer(quick: bool) -> dict | None:
    """ruckig's offline calculate() of the same 1-DoF rest-to-rest move (acceleration-limited: jerk and velocity
    unbounded) against constructing flexctl._core.TimeOptimalTrajectory (which plans it) and against configure()
    of an existing one (ruckig too plans into objects it already has), ns per plan."""
    try:
        from ruckig import InputParameter, Result, Ruckig, Trajectory
    except ImportError:
        print("note: ruckig is not installed (pip install ruckig): its peer row is left out")
        return None
    a = TRAJ["u_max"] / (TRAJ["gamma"] * TRAJ["inertia"])
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [TRAJ["distance"]]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1e300], [a], [float("inf")]
    otg, traj = Ruckig(1), Trajectory(1)
    if otg.calculate(inp, traj) not in (Result.Working, Result.Finished):
        print("note: ruckig rejected the move: its peer row is left out")
        return None
    number = 2_000 if quick else 20_000
    peer = per_call_ns(lambda: otg.calculate(inp, traj), number)
    # the same Python-side work as ruckig's call: a pre-bound callable and its arguments
    make, d, i, u, g = _core.TimeOptimalTrajectory, TRAJ["distance"], TRAJ["inertia"], TRAJ["u_max"], TRAJ["gamma"]
    ours = per_call_ns(lambda: make(d, i, u, g, 1e-3), number)
    core = _core.TimeOptimalTrajectory(TRAJ["distance"], TRAJ["inertia"], TRAJ["u_max"], gamma=TRAJ["gamma"], dt=1e-3)
    # ruckig plans into existing objects; the same for ours is configure() of an existing instance
    cfg = core.config
    ours_configure = per_call_ns(lambda: core.configure(cfg), number)
    return {"name": "ruckig", "ours": "time_optimal_trajectory", "peer_ns": peer, "ours_ns": ours,
            "ours_configure_ns": ours_configure, "unit": "ns per plan", "peer_duration": traj.duration,
            "ours_duration": core.duration}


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
    for name in SHAPERS:
        entry, peer = shaper_entry(gen, name, args.quick)
        rows.append(entry)
        if name == "impulse_shaper_zvd":
            peers.append(peer)  # scipy.signal.lfilter stays the first peer
    rows.append(smcpe_entry(gen, "smcpe_1x4", 1, 4, args.quick))
    rows.append(smcpe_entry(gen, "smcpe_3x2", 3, 2, args.quick))
    rows.append(mirror_descent_entry(gen, args.quick))
    rows.append(trajectory_entry(args.quick))
    rows.append(repetitive_learning_entry(gen, args.quick))
    rows.append(state_feedback_entry(gen, args.quick))
    rows.append(command_table_entry(gen, args.quick))
    for name, g, depth in (("preisach_g32_m4", 32, 4), ("preisach_g32_m16", 32, 16), ("preisach_g128_m32", 128, 32)):
        rows.append(preisach_entry(name, g, depth, args.quick))
    for name, g, depth in (("cnia_g32_m16", 32, 16), ("cnia_g128_m32", 128, 32)):
        rows.append(cnia_entry(name, g, depth, args.quick))
    rk = ruckig_peer(args.quick)
    if rk is not None:
        peers.append(rk)

    def row(name: str, nr: dict, r: dict | None) -> dict:
        r = r or {}
        return {"name": name, "native_ns": nr.get("native_ns"), "native_worst_ns": nr.get("native_worst_ns"),
                "instructions": nr.get("instructions"), "mispredicts": nr.get("mispredicts"),
                "batch_instructions": nr.get("batch_instructions"), "python_ns": r.get("python_ns"),
                "batch_ns": r.get("batch_ns"), "reference_ns": r.get("reference_ns"), "sizeof": nr.get("sizeof")}

    results = [row(r["name"], nat.get(r["name"], {}), r) for r in rows]
    for name, nr in nat.items():  # native-only entries (no binding/reference row above)
        if name not in {r["name"] for r in results}:
            results.append(row(name, nr, None))
    machine = {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
               "python": platform.python_version(), "numpy": np.__version__, "cpus": os.cpu_count()}
    report = {"machine": machine, "results": results, "peers": peers}

    fmt = lambda v, p=1: "-" if v is None else f"{v:.{p}f}"  # noqa: E731
    print(f"{'controller':30s} {'native ns':>10s} {'worst ns':>9s} {'instr':>7s} {'mispred':>8s} {'batch instr':>11s} "
          f"{'_core 1x ns':>11s} {'batch ns':>9s} {'ref ns':>9s} {'sizeof':>7s}")
    for r in results:
        print(f"{r['name']:30s} {fmt(r['native_ns']):>10s} {fmt(r['native_worst_ns']):>9s} "
              f"{fmt(r['instructions'], 1):>7s} {fmt(r['mispredicts'], 4):>8s} {fmt(r['batch_instructions'], 1):>11s} "
              f"{fmt(r['python_ns']):>11s} {fmt(r['batch_ns']):>9s} {fmt(r['reference_ns']):>9s} {r['sizeof'] or '-':>7}")
    for p in peers:
        unit = p.get("unit", "ns/sample")
        extra = (f" (durations {p['peer_duration']:.6g} s vs {p['ours_duration']:.6g} s)"
                 if "peer_duration" in p else "")
        if "ours_configure_ns" in p:
            extra = f"; configure() of an existing instance {p['ours_configure_ns']:.1f} {unit}" + extra
        print(f"peer {p['name']} vs {p['ours']}: {p['peer_ns']:.1f} {unit} vs ours {p['ours_ns']:.1f} {unit}{extra}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
