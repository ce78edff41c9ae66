"""bench/run.py runs and writes the agreed JSON schema (speed itself is never asserted here)."""

from __future__ import annotations

import json
import subprocess
import sys


def test_bench_quick_writes_schema(root, tmp_path, bench_build):
    out = tmp_path / "bench.json"
    proc = subprocess.run([sys.executable, str(root / "bench" / "run.py"), "--quick", "--json", str(out),
                           "--build", str(bench_build)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-4000:]
    data = json.loads(out.read_text())
    assert set(data) == {"machine", "results", "peers"}
    names = {r["name"] for r in data["results"]}
    assert {"impulse_shaper_zvd", "impulse_shaper_5split", "smcpe_1x4", "smcpe_3x2", "mirror_descent_ism_3",
            "time_optimal_trajectory", "repetitive_learning_smc_3x100"} <= names
    assert {"state_feedback_4", "command_table_5"} <= names
    for r in data["results"]:
        assert {"name", "native_ns", "native_worst_ns", "instructions", "python_ns", "batch_ns",
                "reference_ns", "mispredicts"} <= set(r)
        assert r["native_ns"] > 0 and r["native_worst_ns"] >= r["native_ns"]
    assert data["peers"][0]["name"] == "scipy.signal.lfilter" and data["peers"][0]["peer_ns"] > 0
