"""Shared fixtures: the repository root and the once-per-session C++ builds; the slow tier (SLOW, marker ``slow``).

The C++ builds (the test binary with the embedded flags, the native bench, the firmware loop for the host and
the Cortex-M4F, the CMake package with its consumers and exported headers, the examples, and the test binary
under ASan + UBSan) start in one background thread as soon as collection
shows a test needs them; the tests that need a build run last, so the builds compile while the pure-Python
tests run, and a fixture waits for its build only when its first test comes. The two long single-threaded runs
of a build (run_qemu.py's QEMU comparison, bench/run.py --quick) run in the same thread right after their build
(RUNS), so they too overlap the pure-Python tests.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

# One BLAS thread (before numpy loads): the suite runs beside the background C++ builds, where OpenBLAS's own
# threads only contend for the cores (a 120 x 120 eigh ran 100 times slower with two busy threads).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

from flexctl import _devtools  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

settings.register_profile("flexctl", deadline=None, derandomize=True, database=None, print_blob=True)
settings.load_profile("flexctl")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


sys.path.insert(0, str(ROOT / "cpp" / "firmware"))
import run_qemu  # noqa: E402


def _firmware(build: Path) -> Path:
    """cpp/examples for the host (float and double) and, when the tools exist, for the Cortex-M4F:
    host/ and cm4f/ as run_qemu.py --build-dir expects them (it then only re-checks them). When a collected
    test asks for ``qemu_run``, run_qemu.py runs here too, before the build counts as done: its single-threaded
    QEMU run (most of a minute) then overlaps the pure-Python tests instead of trailing the session."""
    run_qemu.build_host(build / "host")
    if not run_qemu.missing_target_tools():
        run_qemu.build_target(build / "cm4f")
    return build


def _qemu_run(build: Path) -> tuple[subprocess.CompletedProcess, Path]:
    """``run_qemu.py --require --json build/qemu.json --build-dir build``: its process and its report file."""
    report = build / "qemu.json"
    cmd = [sys.executable, str(ROOT / "cpp" / "firmware" / "run_qemu.py"), "--require", "--json", str(report),
           "--build-dir", str(build)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1200), report


def _bench_quick(build: Path) -> tuple[subprocess.CompletedProcess, Path]:
    """``bench/run.py --quick --build build`` with its JSON, RESULTS.md and plots in build/quick/."""
    d = build / "quick"
    d.mkdir(exist_ok=True)
    cmd = [sys.executable, str(ROOT / "bench" / "run.py"), "--quick", "--json", str(d / "bench.json"),
           "--build", str(build), "--results", str(d / "RESULTS.md"), "--plot", str(d / "plots")]
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=900), d


def _package(build: Path) -> Path:
    """cpp/ installed into prefix/ (cmake --install), then tests/cmake_consumer built against it with
    find_package into consumer/, with the export_check programs over the headers flexctl.export wrote into gen/."""
    import _export_cases

    _devtools.cmake_build(ROOT / "cpp", build / "core")  # header-only: configures, builds nothing
    _devtools.cmake_install(build / "core", build / "prefix")
    _export_cases.write_headers(build / "gen")
    _devtools.cmake_build(ROOT / "tests" / "cmake_consumer", build / "consumer",
                          {"FLEXCTL_CONSUMER": "package", "FLEXCTL_EXPORT_DIR": str(build / "gen")},
                          prefix_path=[build / "prefix"])
    return build


def _bench(build: Path) -> Path:
    """bench/ built; into the firmware build's directory when that one is already done, so that the m4 step of
    bench/run.py --build finds its cm4f/ (m4_bench.elf and the size probes, configured the same way) built
    instead of compiling the Cortex-M4F images a second time."""
    fw = _FUTURES.get("firmware_build")
    if fw is not None and fw.done() and fw.exception() is None and (fw.result() / "cm4f").is_dir():
        build = fw.result()
    return _devtools.cmake_build(ROOT / "bench", build)


# name -> how to build it into a fresh directory, for each C++ build a fixture can ask for
BUILDS = {
    "cpp_build": lambda d: _devtools.cmake_build(ROOT / "cpp", d, {"FLEXCTL_BUILD_TESTS": "ON"}),
    "firmware_build": _firmware,
    "bench_build": _bench,  # after firmware_build: it reuses that build's cm4f/
    "package_build": _package,
    "examples_build": lambda d: _devtools.cmake_build(ROOT / "examples", d),
    # the same consumer through add_subdirectory(cpp): its one small program only
    "subdirectory_build": lambda d: _devtools.cmake_build(
        ROOT / "tests" / "cmake_consumer", d, {"FLEXCTL_CONSUMER": "subdirectory", "FLEXCTL_SOURCE_DIR": str(ROOT / "cpp")}),
    # -Og without debug info: ASan + UBSan instrumentation of the Eigen templates compiles several times
    # slower at -O2 -g, and -Og compiles in half the CPU time of -O1 (the same checks: UBSan instruments in
    # the front end, ASan every memory access the optimiser leaves, and -Og leaves at least as many); the
    # 1e6-step soak still runs in seconds and reports still name the functions
    "asan_build": lambda d: _devtools.cmake_build(
        ROOT / "cpp", d, {"FLEXCTL_BUILD_TESTS": "ON", "FLEXCTL_SANITIZE": "ON",
                          "CMAKE_CXX_FLAGS_RELEASE": "-Og -DNDEBUG"}, targets=["flexctl_tests"]),
    # the extension itself under ASan + UBSan (-Og, as asan_build), for the call-back and odd-argument tests
    "asan_module_build": lambda d: _devtools.cmake_build(
        ROOT, d, {"FLEXCTL_SANITIZE_MODULE": "ON", "CMAKE_CXX_FLAGS_RELEASE": "-Og -DNDEBUG",
                  "SKBUILD_PROJECT_NAME": "flexctl", "SKBUILD_PROJECT_VERSION": _devtools.version(),
                  "pybind11_DIR": _devtools.pybind11_cmake_dir()}, targets=["_core"]),
}
# fixture -> (its build, the long single-threaded run it makes of that build). When a collected test asks for the
# fixture, the background thread runs it right after the build, before the build counts as done (so nothing else
# touches that build meanwhile): the run overlaps the pure-Python tests instead of trailing the session.
RUNS = {
    "qemu_run": ("firmware_build", _qemu_run),
    "bench_quick_run": ("bench_build", _bench_quick),
}
_POOL = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="flexctl-build")
_FUTURES: dict[str, concurrent.futures.Future] = {}
_WANTED_RUNS: set[str] = set()  # RUNS a collected test asks for
_RUN_RESULTS: dict[str, object] = {}


def _build(name: str) -> Path:
    build = Path(tempfile.mkdtemp(prefix=f"flexctl-{name}-"))
    atexit.register(shutil.rmtree, build, True)
    done = BUILDS[name](build)
    for run, (of, fn) in RUNS.items():
        if of == name and run in _WANTED_RUNS:
            try:
                _RUN_RESULTS[run] = fn(done)
            except Exception:  # noqa: BLE001 - the fixture runs it again and the test reports the failure
                pass
    return done


def run_of(name: str):
    """The result of RUNS[name] over its finished build (made now if the background thread did not make it)."""
    of, fn = RUNS[name]
    build = build_dir(of)
    return _RUN_RESULTS[name] if name in _RUN_RESULTS else fn(build)


def _start(name: str) -> concurrent.futures.Future:
    if name not in _FUTURES:
        _FUTURES[name] = _POOL.submit(_build, name)
    return _FUTURES[name]


# fixtures that ask for a build through request.getfixturevalue (after a check of their own)
_INDIRECT = {"sanitize_build": "asan_build", "sanitize_module_build": "asan_module_build"}


def _builds_of(item) -> list[str]:
    names = [_INDIRECT.get(f, f) for f in getattr(item, "fixturenames", ())]
    return [n for n in BUILDS if n in names]


# The slow tier (``python -m pytest -m slow``; ``python -m pytest`` deselects it, pyproject's addopts): every test
# that needs a C++ build of BUILDS (found by _builds_of), the long contract runs of CONTRACT_LONG, and SLOW, by
# module, function or one parametrisation (its id). What stays is the developer loop: every registry row's contract
# (invalid configurations, statuses, determinism), fault semantics and core == reference per core class, the closed
# forms and the hypothesis tests.
SLOW = [
    # each demo, run once through the command line (tests/_demo_cache.py): 3-20 s a demo
    "test_demos.py::test_shaping_demo_numbers",
    "test_demos.py::test_learning_robot_demo_numbers",
    "test_demos.py::test_plot_written",
    "test_demos.py::test_hysteresis_demo_numbers",
    "test_demos.py::test_mirror_descent_arm_claims",
    "test_demos.py::test_plot_without_extension_reports_the_file_written",
    "test_calibrate_cli.py::test_calibrate_demo_closes_the_loop",
    "test_reproductions.py",
    "test_stm.py",
    # calibrate end to end on a 200 000-sample record and with its figure
    "test_calibrate_cli.py::test_psd_mode_reads_a_broadband_record",
    "test_calibrate_cli.py::test_plot_is_written",
    # mypy's stubtest and a mypy run over the stub: 8-10 s each, mypy's start-up
    "test_stubs.py::test_stubtest_finds_no_inconsistency",
    "test_stubs.py::test_stub_types_check_real_code",
    # bench/threads.py --quick, a bench run in a subprocess; a local dask cluster's start-up (the thread and
    # process executors stay); two fresh interpreters importing flexctl in either order
    "test_sweep_executors.py::test_bench_threads_runs",
    "test_sweep_executors.py::test_dask_executor_gives_the_serial_table",
    "test_recommend.py::test_reexported_from_shaping_and_importable_first",
    # 3300 steps of the hub-beam's integrator through a Python callback (the plant's other tests stay)
    "test_hub_beam.py::test_simulate_closed_loop_matches_open_loop",
    # long core == reference runs (8 shapes x 1e4 steps; 1e4 steps an example); the contract and the short
    # hypothesis runs keep core == reference in the fast tier
    "test_smcpe_core.py::test_cpp_equals_reference_long_random_run",
    "test_mirror_descent_ism_core.py::test_core_equals_reference_over_long_runs",
    # 1.5e4 closed-loop steps through a Python-loop controller at three stiffnesses (test_faults_match and the
    # reference-loop tests keep that equality in the fast tier)
    "test_closed_loop.py::test_two_mass_equals_python_loop",
    # 100 hypothesis examples near the float range (the contract's huge-value runs of smcpe_1x1 stay)
    "test_smcpe_core.py::test_cpp_equals_reference_at_the_edge_of_the_float_range",
    # the EI family's defining properties at vtol 0.02 and 0.1 (12 root findings each; vtol 0.05 stays)
    *(f"test_shaping.py::test_ei_family_defining_properties[{vtol}-{zeta}]"
      for vtol in (0.02, 0.1) for zeta in (0.0, 0.02, 0.1, 0.2)),
    # a second spelling of a refusal already checked, each a fresh interpreter
    "test_demos.py::test_bad_plot_target_fails_before_the_demo_runs[{tmp}/out.PNGX-unsupported file type]",
    "test_demos.py::test_bad_plot_target_fails_before_the_demo_runs[   -empty]",
    # matplotlib drawing and writing each figure (the argument checks of flexctl.plot stay)
    "test_plot.py::test_each_function_writes_a_png",
    "test_plot.py::test_residual_curves_and_bands_are_shapings",
]
# test_contract's long runs (fault semantics over >= 1e5 steps, core == reference over 3000 steps with faults, the
# one-huge-value replays): the first REGISTRY row of each core class in the fast tier, its other shapes slow
CONTRACT_LONG = ("test_fault_semantics", "test_core_equals_reference",
                 "test_one_huge_value_never_makes_a_moderate_input_fault")


def _is_slow(item) -> bool:
    module, name = item.path.name, getattr(item, "originalname", item.name)
    if _builds_of(item) or not {module, f"{module}::{name}", f"{module}::{item.name}"}.isdisjoint(SLOW):
        return True
    if module == "test_contract.py" and name in CONTRACT_LONG:
        import contract

        row = item.callspec.params["row"]
        return row is not next(r for r in contract.REGISTRY if r.core is row.core)
    return False


def _check_slow(items) -> None:
    """Every entry of SLOW names a test module, and a function of it (when that module was collected)."""
    modules = {item.path.name: item.module for item in items if getattr(item, "module", None) is not None}
    for entry in SLOW:
        module, _, name = entry.partition("::")
        if not (ROOT / "tests" / module).is_file() or (
                name and module in modules and not hasattr(modules[module], name.split("[")[0])):
            raise pytest.UsageError(f"tests/conftest.py SLOW names no test: {entry}")


@pytest.hookimpl(tryfirst=True)  # before the mark plugin's -m deselection reads the markers
def pytest_collection_modifyitems(session, config, items):
    """Tests that need a C++ build run last, in the order the builds finish (BUILDS order), so the pure-Python
    tests run while the background thread compiles; the order within each group is kept. Every test of the slow
    tier (_is_slow) is marked ``slow``, which pyproject's addopts deselect by default."""
    _check_slow(items)
    for item in items:
        if _is_slow(item):
            item.add_marker(pytest.mark.slow)

    def rank(item):
        b = _builds_of(item)
        return max(list(BUILDS).index(n) + 1 for n in b) if b else 0
    items[:] = sorted(items, key=rank)  # stable


def pytest_collection_finish(session):
    if session.config.option.collectonly:
        return  # nothing runs: no build
    _WANTED_RUNS.update(r for item in session.items for r in RUNS if r in getattr(item, "fixturenames", ()))
    needed = {n for item in session.items for n in _builds_of(item)}
    for name in BUILDS:  # in this order: the order in which the tests need them
        if name in needed:
            _start(name)


def build_dir(name: str) -> Path:
    """The finished build ``name`` of BUILDS (started now if collection did not start it)."""
    try:
        return _start(name).result()
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"C++ build {name} failed:\n{(exc.output or '')[-6000:]}")


@pytest.fixture(scope="session")
def cpp_build() -> Path:
    """cpp/ configured with FLEXCTL_BUILD_TESTS=ON and built (tests + strict header checks)."""
    return build_dir("cpp_build")


@pytest.fixture(scope="session")
def bench_build() -> Path:
    """bench/ built (the native benchmark bench_flexctl); bench/run.py --build reuses it."""
    return build_dir("bench_build")


@pytest.fixture(scope="session")
def firmware_build() -> Path:
    """cpp/examples built for the host (host/) and, when the tools exist, the Cortex-M4F (cm4f/)."""
    return build_dir("firmware_build")


@pytest.fixture(scope="session")
def package_build() -> Path:
    """cpp/ installed (prefix/), the consumer built by find_package (consumer/), the exported headers (gen/)."""
    return build_dir("package_build")


@pytest.fixture(scope="session")
def examples_build() -> Path:
    """examples/ built (one program per NN_name.cpp)."""
    return build_dir("examples_build")


@pytest.fixture(scope="session")
def subdirectory_build() -> Path:
    """tests/cmake_consumer built with add_subdirectory(cpp)."""
    return build_dir("subdirectory_build")


@pytest.fixture(scope="session")
def asan_build() -> Path:
    """The same tests under ASan + UBSan (FLEXCTL_SANITIZE=ON), flexctl_tests only."""
    return build_dir("asan_build")


@pytest.fixture(scope="session")
def asan_module_build() -> Path:
    """The extension _core under ASan + UBSan (FLEXCTL_SANITIZE_MODULE=ON), _core only."""
    return build_dir("asan_module_build")


@pytest.fixture(scope="session")
def qemu_run(firmware_build) -> tuple[subprocess.CompletedProcess, Path]:
    """cpp/firmware/run_qemu.py --require --json over firmware_build: the process and the JSON report (RUNS)."""
    return run_of("qemu_run")


@pytest.fixture(scope="session")
def bench_quick_run(bench_build) -> tuple[subprocess.CompletedProcess, Path]:
    """bench/run.py --quick over bench_build: the process and the directory of its outputs (RUNS)."""
    return run_of("bench_quick_run")


@pytest.fixture(scope="session")
def cpp_test_run(cpp_build) -> subprocess.CompletedProcess:
    """The C++ test binary, run once per session (its output is read by several tests)."""
    return subprocess.run([str(cpp_build / "tests" / "flexctl_tests")], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=900)
