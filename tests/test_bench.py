"""bench/run.py --quick runs once and writes every controller row with every field, the peers, the scaling
tables, the targets and RESULTS.md (speed itself is never asserted here: no timing assertions)."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import sys
from pathlib import Path

import pytest

from flexctl import _core

BENCH_CASES = Path(__file__).resolve().parents[1] / "cpp" / "tests" / "support" / "bench_cases.hpp"


def case_lines(kind: str) -> dict[str, list[str]]:
    """stem -> the names of bench_cases.hpp's one-line list FLEXCTL_<kind>_<stem> (kind BENCH_ROWS: its rows,
    the second argument of each R(...); SIZE_PROBES: its probes, P(probe))."""
    out = {}
    for line in BENCH_CASES.read_text().splitlines():
        m = re.match(rf"#define FLEXCTL_{kind}_(\w+)\((\w)\) (.*)", line)
        if m:
            args = re.findall(rf"\b{m.group(2)}\(([^)]*)\)", m.group(3))
            out[m.group(1)] = [a.split(",")[1 if kind == "BENCH_ROWS" else 0].strip() for a in args]
    return out


def registry_stems() -> list[str]:
    return [stem for stem, _ in _core.CONTROLLERS]


#: field -> the tools without which it may be null (README "Benchmarks" names them)
FIELDS = {"native_ns": (), "native_p99_ns": (), "native_worst_ns": (), "ops": (), "python_ns": (), "floor_ns": (),
          "batch_ns": (), "reference_ns": (), "sizeof": (), "instructions_per_op": ("valgrind",),
          "instructions": ("valgrind",), "mispredicts": ("valgrind",), "batch_instructions": ("valgrind",),
          **{f: ("arm-none-eabi-g++", "qemu-system-arm") for f in ("m4_instructions", "m4_text", "m4_data", "m4_bss")}}


#: fields that are None for a row without a hand count of operations (bench/run.py's native_ops: optional)
OPTIONAL = ("ops", "instructions_per_op")


def run_ops(name: str) -> float | None:
    """The row's hand count of operations, as bench/run.py gives it (a CNIA row's with one trial per step)."""
    return bench_run(BENCH_CASES.parents[3]).native_ops(name, {"cnia_trials": {name: 1.0}})


def _have(tool: str) -> bool:
    return shutil.which(tool) is not None


@pytest.fixture(scope="module")
def quick(bench_quick_run):
    # bench/run.py --quick --json <d>/bench.json --build <bench_build> --results <d>/RESULTS.md --plot <d>/plots
    # (tests/_builds.py RUNS: run right after the build)
    proc, d = bench_quick_run
    assert proc.returncode == 0, proc.stdout[-4000:]
    return json.loads((d / "bench.json").read_text()), (d / "RESULTS.md").read_text(), d


@pytest.mark.slow  # bench/run.py --quick over bench_build
def test_every_row_has_every_field(quick):
    data, _, _ = quick
    assert {"machine", "toolchain", "date", "results", "peers", "scaling", "targets", "floor_ns"} <= set(data)
    by = {r["name"]: r for r in data["results"]}
    rows = [name for stem in registry_stems() for name in case_lines("BENCH_ROWS")[stem]]
    assert set(rows) <= set(by) and set(by) == {*rows, "recommend_12_modes"}, (rows, sorted(by))
    for name in rows:
        r = by[name]
        for field, tools in FIELDS.items():
            assert field in r, (name, field)
            if r[field] is None and not (field in OPTIONAL and run_ops(name) is None):
                assert tools and not all(_have(t) for t in tools), f"{name}.{field} is null with every tool present"
        assert r["native_ns"] > 0 and r["native_worst_ns"] >= r["native_p99_ns"] >= r["native_ns"]
        assert r["floor_ns"] > 0 and r["python_ns"] > 0
        assert (r["ops"] is None) == (run_ops(name) is None) and (r["ops"] is None or r["ops"] > 0)
        if r["instructions"] is not None and r["ops"] is not None:  # the ratio is the two columns', not a separate estimate
            assert r["instructions_per_op"] == pytest.approx(r["instructions"] / r["ops"])


def bench_run(root):
    sys.path.insert(0, str(root / "bench"))
    spec = importlib.util.spec_from_file_location("bench_run", root / "bench" / "run.py")
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    return run


def test_every_registry_controller_has_its_bench_rows_and_size_probes(root):
    """Every controller of _core.CONTROLLERS (the registry, in its order) has bench rows and size probes in
    bench_cases.hpp, each row named after it; bench/run.py makes each row's Python row from the controller's
    contract rows (a real configuration: the core and the reference construct). Its hand count of operations
    (bench/run.py's native_ops, the instructions / op column) is optional: a row without one has ops None."""
    rows, probes = case_lines("BENCH_ROWS"), case_lines("SIZE_PROBES")
    assert list(rows) == registry_stems() and list(probes) == registry_stems(), (list(rows), list(probes))
    run = bench_run(root)
    for stem in registry_stems():
        assert rows[stem] and probes[stem], stem
        assert all(run.stem_of(name) == stem for name in rows[stem] + probes[stem]), (stem, rows[stem], probes[stem])
    names = [name for stem in registry_stems() for name in rows[stem]]
    specs = run.python_rows(names)
    assert list(specs) == names
    for name, spec in specs.items():
        assert spec.id == name and spec.core is dict(_core.CONTROLLERS)[run.stem_of(name)]
        spec.make("core"), spec.make("reference")


def test_ops_are_the_hand_counts(root):
    """The counts the comments derive (a change of a formula shows here)."""
    run = bench_run(root)
    assert run.smcpe_ops(1, 4) == 30 and run.smcpe_ops(3, 2) == 72 and run.smcpe_ops(1, 1) == 16
    assert run.shaper_ops(5) == 11 and run.shaper_ops(10) == 21
    assert run.repetitive_learning_ops(199) == pytest.approx(1954.8)
    assert run.cnia_ops(0.0) == 2 + run.PREISACH_OPS


@pytest.mark.slow  # bench/run.py --quick over bench_build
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


@pytest.mark.slow  # bench/run.py --quick over bench_build
def test_scaling_targets_results_and_plots(quick):
    data, results, d = quick
    titles = " ".join(t["title"] for t in data["scaling"])
    for what in ("Smcpe", "ImpulseShaper", "memory", "grid", "shapes N", "kernel span", "run() length"):
        assert what in titles
    smcpe = next(t for t in data["scaling"] if t["title"].startswith("Smcpe"))
    assert [r[0] for r in smcpe["rows"]] == [f"{m}x{n}" for m in (1, 2, 3) for n in (1, 2, 3, 4)]
    assert all(t["met"] in (True, False, None) for t in data["targets"]) and len(data["targets"]) > 10
    for r in data["results"]:
        assert f"| {r['name']} |" in results
    assert "QEMU does not model cycles" in results
    assert len(data["plots"]) == len(data["scaling"]) and all((d / "plots").joinpath(p.split("/")[-1]).is_file()
                                                               for p in data["plots"])


def test_m4_parse_subtracts_the_empty_wrapper_and_calibrates(root):
    """Instructions per step = (ticks - empty ticks) / steps / (ticks per instruction of the calibration loop)."""
    sys.path.insert(0, str(root / "bench"))
    import m4

    probes = {"smcpe_1x4": ("smcpe", "Smcpe"), "smcpe_3x2": ("smcpe", "Smcpe"), "cnia": ("cnia", "Cnia"),
              "time_optimal_trajectory": ("time_optimal_trajectory", "TimeOptimalTrajectory")}
    assert m4.size_probe("smcpe_3x2", probes) == "smcpe_3x2" and m4.size_probe("cnia_g32_m16", probes) == "cnia"
    assert m4.size_probe("time_optimal_trajectory", probes) == "time_optimal_trajectory"
    assert m4.size_probe("smcpe_2x2", probes) is None  # two probes of the controller, neither of that name
    text = ("calib ticks=52428 instructions=2097152\ncase name=empty steps=2048 ticks=614\n"
            "case name=smcpe_1x4 steps=2048 ticks=7373\ncase name=other steps=1024 ticks=1331\nresult=PASS\n")
    got = m4.parse(text)
    per_tick = 2097152 / 52428
    assert set(got) == {"smcpe_1x4", "other"}
    assert got["smcpe_1x4"] == pytest.approx((7373 - 614) / 2048 * per_tick)
    assert got["other"] == pytest.approx((1331 - 614 / 2) / 1024 * per_tick)
    with pytest.raises(RuntimeError):
        m4.parse(text.replace("result=PASS", "result=FAIL"))
