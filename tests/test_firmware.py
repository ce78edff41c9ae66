"""The firmware loop (cpp/examples/firmware_loop.cpp) on the host and on a Cortex-M4F under QEMU.

The host part always runs (it needs only a C++17 compiler and cmake). The QEMU comparison needs
arm-none-eabi-g++ and qemu-system-arm: without them it is skipped with a reason naming the missing
tools, unless FLEXCTL_REQUIRE_QEMU is set (CI sets it to 1), when their absence is a failure.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import pytest

from flexctl import _core

REPO = Path(__file__).resolve().parents[1]
FIRMWARE = REPO / "cpp" / "firmware"
sys.path.insert(0, str(FIRMWARE))
import run_qemu  # noqa: E402

pytestmark = pytest.mark.slow  # the firmware loop's C++ builds (firmware_build) and the QEMU run

TRACKING = [f"{path}/k={k:g}" for path in ("to", "si") for k in (0.4, 1.0, 3.5)]
LEARNING = ["rl/k=1"]  # RepetitiveLearningSmc on a periodic task (its own plant and metrics)
CASES = TRACKING + LEARNING  # float == double on these
MD_CASES = [f"md/k={k:g}" for k in (0.4, 1.0, 3.5)]  # MirrorDescentIsm<Scalar, 3> on three joints
SF_CASES = [f"sf/k={k:g}" for k in (0.4, 1.0, 3.5)]  # CommandTable -> StateFeedback<Scalar, 2, 1, 1>, mass x'' = k u


def _require_qemu() -> bool:
    return os.environ.get("FLEXCTL_REQUIRE_QEMU", "") not in ("", "0")


@pytest.fixture(scope="module")
def build_root(firmware_build) -> Path:
    """The background build of tests/_builds.py (host/ and cm4f/): shared by the host runs and run_qemu.py."""
    return firmware_build


@pytest.fixture(scope="module")
def host_runs(build_root) -> dict:
    exes = run_qemu.build_host(build_root / "host")  # up to date: only re-checked
    runs = {}
    for scalar, exe in exes.items():
        rc, text = run_qemu.run_program([str(exe)], timeout=300)
        runs[scalar] = (rc, text, run_qemu.parse(text))
    return runs


@pytest.mark.parametrize("scalar", ["float", "double"])
def test_host_loop_tracks_under_stiffness_error(host_runs, scalar):
    rc, text, out = host_runs[scalar]
    assert rc == 0, text
    assert out["result"] == "PASS", text
    assert out["heap_calls"] == 0, "the control loop allocated"
    assert sorted(out["cases"]) == sorted(CASES + MD_CASES + SF_CASES), text
    for key in MD_CASES:  # tracked into the eps dead zone (2e-3) from s(0) = 0, within the joint limits
        c = out["cases"][key]
        assert c["faults"] == 0 and c["ok"] == 1 and c["final_error"] <= 5e-3, (key, c)
        assert 0.1 < c["peak_u"] <= 5.0 and c["max_du"] < 1.0 and c["overshoot"] <= 5e-3, (key, c)
    for key in TRACKING:
        c = out["cases"][key]
        for m in run_qemu.METRICS:
            assert math.isfinite(c[m]), (key, m, c[m])
        assert c["faults"] == 0 and c["ok"] == 1, (key, c)
        # Stable and settled at k = 0.4, 1 and 3.5 (outside the seed's H-infinity range).
        assert c["final_error"] <= 1e-3, (key, c)
        if key.endswith("k=1"):  # nominal plant: settles to the float resolution of x2
            assert c["final_error"] <= 1e-6, (key, c)
        assert c["overshoot"] <= 0.2, (key, c)
        # The clamp holds, and the controller did work (a dead loop would give 0).
        assert 0.1 < c["peak_u"] <= 1.0, (key, c)
        # jumps stay well inside the full range (2): no bang-bang chatter between the limits
        assert 0.3 < c["max_du"] < 1.0, (key, c)
    # the CNIA case: Gamma(Gamma^-1(f_d)) within the tolerance, the uncompensated hysteresis far outside it
    h = out["hysteresis"]
    assert h["ok"] == 1 and h["faults"] == 0, text
    assert h["max_error"] <= h["tolerance"] < h["uncompensated"] / 10, h
    assert 1 <= h["iterations_mean"] <= h["iterations_max"] <= 60, h


@pytest.mark.parametrize("scalar", ["float", "double"])
def test_host_loop_command_table_and_state_feedback(host_runs, scalar):
    """The dyadic design is exact on the nominal plant (error 0, u = u_ff = +-4); a gain error of 0.4 or 3.5 is
    corrected by the feedback (0.4 saturates at 12), the error half a second after the move well below the move."""
    cases = host_runs[scalar][2]["cases"]
    nominal = cases["sf/k=1"]
    assert nominal["final_error"] == 0.0 and nominal["overshoot"] == 0.0 and nominal["peak_u"] == 4.0, nominal
    assert nominal["max_du"] == 8.0, nominal  # the bang-bang switch of the table, and nothing else
    for key in ("sf/k=0.4", "sf/k=3.5"):
        c = cases[key]
        assert c["faults"] == 0 and c["ok"] == 1 and 1e-5 < c["final_error"] <= 2e-2, (key, c)
        assert c["peak_u"] <= 12.0 and c["overshoot"] <= 0.1, (key, c)
    assert cases["sf/k=0.4"]["peak_u"] == 12.0  # k = 0.4 needs 4 / 0.4 = 10 plus feedback: the clamp at 12 holds
    f, d = host_runs["float"][2]["cases"], host_runs["double"][2]["cases"]
    for key in SF_CASES:
        for m in run_qemu.METRICS:
            assert run_qemu.close(f[key][m], d[key][m], rtol=1e-2, atol=1e-8), (key, m, f[key][m], d[key][m])


@pytest.mark.parametrize("scalar", ["float", "double"])
def test_host_loop_learns_the_periodic_task(host_runs, scalar):
    c = host_runs[scalar][2]["cases"]["rl/k=1"]
    assert c["faults"] == 0 and c["ok"] == 1, c
    # final_error / overshoot: RMS / max |e| of the 10th period; first_error: RMS of the first
    assert c["final_error"] <= 0.1 * c["first_error"], c
    assert c["overshoot"] <= 2e-3 and 0.0 < c["peak_u"] <= 20.0, c


def test_host_float_matches_double(host_runs):
    f, d = host_runs["float"][2], host_runs["double"][2]
    for key in CASES:
        for m in run_qemu.METRICS:
            a, b = f["cases"][key][m], d["cases"][key][m]
            # float resolution near 1 is 6e-8: the k = 1 final errors (~1e-8 float, ~1e-11 double)
            # are noise, everything larger must agree relatively.
            assert run_qemu.close(a, b, rtol=1e-3, atol=1e-8), (key, m, a, b)


def test_host_latency_reported(host_runs):
    lat = host_runs["float"][2]["latency"]
    assert set(lat) == {"to", "si", "clock_overhead"}
    for name, v in lat.items():
        assert v["steps"] >= 1_000_000
        assert 0 <= v["p50_ns"] <= v["p99_ns"] <= v["p99.9_ns"] <= v["max_ns"], (name, v)
    # Two ~30-flop chains: microseconds at the median would mean something is badly wrong.
    assert lat["to"]["p50_ns"] < 5000 and lat["si"]["p50_ns"] < 5000, lat


def test_qemu_cortex_m4_matches_host(qemu_run, build_root):
    missing = run_qemu.missing_target_tools()
    if missing and not _require_qemu():
        pytest.skip(f"{', '.join(missing)} not found; set FLEXCTL_REQUIRE_QEMU=1 to make this a failure")
    # run_qemu.py --require --json REPORT --build-dir <firmware_build> (tests/_builds.py: right after the build)
    p, report = qemu_run
    assert p.returncode == 0, p.stdout + p.stderr
    r = json.loads(report.read_text())
    assert r["ok"] and not r["skipped"]
    assert r["target"]["result"] == "PASS" and r["target"]["heap_calls"] == 0
    assert sorted(r["target"]["cases"]) == sorted(CASES + MD_CASES + SF_CASES)
    assert all(row["ok"] for row in r["comparison"])
    assert r["target"]["hysteresis"]["ok"] == 1 and any(row["case"] == "hysteresis" for row in r["comparison"])
    # every controller of the registry has its size probes (bench_cases.hpp), every probe was built and measured
    probes = run_qemu.sizes.probes(run_qemu.sizes.find_probe_dir(build_root / "cm4f"))
    assert [s["probe"] for s in r["sizes"]] == list(probes)
    assert list(dict.fromkeys(s["stem"] for s in r["sizes"])) == [stem for stem, _ in _core.CONTROLLERS]
    assert all(s["controller"] == dict(_core.CONTROLLERS)[s["stem"]].__name__ for s in r["sizes"])
    assert all(s["text"] > 0 and s["instance"] > 0 for s in r["sizes"])
