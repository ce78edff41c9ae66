"""bench/run.py --quick runs once and writes every controller row with every field, the peers, the scaling
tables, the targets and RESULTS.md (speed itself is never asserted here: no timing assertions)."""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys

import pytest

ROWS = {"impulse_shaper_zvd", "impulse_shaper_5split", "smcpe_1x4", "smcpe_3x2", "mirror_descent_ism_3",
        "time_optimal_trajectory", "repetitive_learning_smc_3x100", "preisach_g32_m4", "preisach_g32_m16",
        "preisach_g128_m32", "cnia_g32_m16", "cnia_g128_m32", "state_feedback_4", "command_table_5"}
#: field -> the tools without which it may be null (README "Benchmarks" names them)
FIELDS = {"native_ns": (), "native_p99_ns": (), "native_worst_ns": (), "ops": (), "python_ns": (), "floor_ns": (),
          "batch_ns": (), "reference_ns": (), "sizeof": (), "instructions_per_op": ("valgrind",),
          "instructions": ("valgrind",), "mispredicts": ("valgrind",), "batch_instructions": ("valgrind",),
          **{f: ("arm-none-eabi-g++", "qemu-system-arm") for f in ("m4_instructions", "m4_text", "m4_data", "m4_bss")}}


def _have(tool: str) -> bool:
    return shutil.which(tool) is not None


@pytest.fixture(scope="module")
def quick(bench_quick_run):
    # bench/run.py --quick --json d/bench.json --build <bench_build> --results d/RESULTS.md --plot d/plots
    # (conftest.RUNS: run right after the build)
    proc, d = bench_quick_run
    assert proc.returncode == 0, proc.stdout[-4000:]
    return json.loads((d / "bench.json").read_text()), (d / "RESULTS.md").read_text(), d


def test_every_row_has_every_field(quick):
    data, _, _ = quick
    assert {"machine", "toolchain", "date", "results", "peers", "scaling", "targets", "floor_ns"} <= set(data)
    by = {r["name"]: r for r in data["results"]}
    assert ROWS <= set(by)
    for name in ROWS:
        r = by[name]
        for field, tools in FIELDS.items():
            assert field in r, (name, field)
            if r[field] is None:
                assert tools and not all(_have(t) for t in tools), f"{name}.{field} is null with every tool present"
        assert r["native_ns"] > 0 and r["native_worst_ns"] >= r["native_p99_ns"] >= r["native_ns"]
        assert r["ops"] > 0 and r["floor_ns"] > 0 and r["python_ns"] > 0
        if r["instructions"] is not None:  # the ratio is the two columns', not a separate estimate
            assert r["instructions_per_op"] == pytest.approx(r["instructions"] / r["ops"])


def test_ops_are_the_hand_counts(root):
    """The counts the comments derive (a change of a formula shows here)."""
    sys.path.insert(0, str(root / "bench"))
    spec = importlib.util.spec_from_file_location("bench_run", root / "bench" / "run.py")
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    assert run.smcpe_ops(1, 4) == 30 and run.smcpe_ops(3, 2) == 72 and run.smcpe_ops(1, 1) == 16
    assert run.shaper_ops(5) == 11 and run.shaper_ops(10) == 21
    assert run.repetitive_learning_ops(199) == pytest.approx(1954.8)
    assert run.cnia_ops(0.0) == 2 + run.PREISACH_OPS


def test_peers_and_their_checks(quick):
    data, _, _ = quick
    names = [p["name"] for p in data["peers"]]
    assert names[0] == "scipy.signal.lfilter"
    expected = {"scipy.signal.lfilter", "numpy shifted slices", "scipy.signal.dlsim", "numpy relay grid"}
    if importlib.util.find_spec("ruckig"):
        expected |= {"ruckig calculate()", "ruckig update()"}
    if importlib.util.find_spec("control"):
        expected.add("control.forced_response")
    assert expected <= set(names)
    for p in data["peers"]:
        assert {"name", "ours", "peer_ns", "ours_ns", "unit", "check"} <= set(p)
        assert p["peer_ns"] > 0 and p["ours_ns"] > 0
        if p["name"].startswith("ruckig"):
            assert p["peer_duration"] == pytest.approx(p["ours_duration"], rel=1e-9)


def test_scaling_targets_results_and_plots(quick):
    data, results, d = quick
    titles = " ".join(t["title"] for t in data["scaling"])
    for what in ("Smcpe", "ImpulseShaper", "memory", "grid", "shapes N", "kernel span", "run() length"):
        assert what in titles
    smcpe = next(t for t in data["scaling"] if t["title"].startswith("Smcpe"))
    assert [r[0] for r in smcpe["rows"]] == [f"{m}x{n}" for m in (1, 2, 3) for n in (1, 2, 3, 4)]
    assert all(t["met"] in (True, False, None) for t in data["targets"]) and len(data["targets"]) > 10
    for row in ROWS:
        assert f"| {row} |" in results
    assert "QEMU does not model cycles" in results
    assert len(data["plots"]) == len(data["scaling"]) and all((d / "plots").joinpath(p.split("/")[-1]).is_file()
                                                               for p in data["plots"])


def test_m4_parse_subtracts_the_empty_wrapper_and_calibrates(root):
    """Instructions per step = (ticks - empty ticks) / steps / (ticks per instruction of the calibration loop)."""
    sys.path.insert(0, str(root / "bench"))
    import m4

    text = ("calib ticks=52428 instructions=2097152\ncase name=empty steps=2048 ticks=614\n"
            "case name=smcpe_1x4 steps=2048 ticks=7373\ncase name=other steps=1024 ticks=1331\nresult=PASS\n")
    got = m4.parse(text)
    per_tick = 2097152 / 52428
    assert set(got) == {"smcpe_1x4", "other"}
    assert got["smcpe_1x4"] == pytest.approx((7373 - 614) / 2048 * per_tick)
    assert got["other"] == pytest.approx((1331 - 614 / 2) / 1024 * per_tick)
    with pytest.raises(RuntimeError):
        m4.parse(text.replace("result=PASS", "result=FAIL"))
