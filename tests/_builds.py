"""The once-per-session C++ builds of the test suite, made in one background thread (conftest.py's fixtures and
hooks delegate here).

The C++ builds (the test binary with the embedded flags, the native bench, the firmware loop for the host and
the Cortex-M4F, the CMake package with its consumers and exported headers, the examples, and the test binary and
the extension under ASan + UBSan) start in one background thread as soon as collection shows a test needs them
(:func:`start_needed`); the tests that need a build run last (:func:`rank`), so the builds compile while the
pure-Python tests run, and a fixture waits for its build only when its first test comes (:func:`build_dir`). The
two long single-threaded runs of a build (run_qemu.py's QEMU comparison, bench/run.py --quick) run in the same
thread right after their build (RUNS), so they too overlap the pure-Python tests.

Every test that needs a build belongs to the slow tier and says so where it stands (``@pytest.mark.slow`` or a
module's ``pytestmark``): :func:`needs_build` names the builds a collected test asks for, and conftest.py refuses a
test that needs one without carrying the mark.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from flexctl import _devtools

ROOT = Path(__file__).resolve().parents[1]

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


# name -> how to build it into a fresh directory, for each C++ build a fixture can ask for (each is a session
# fixture of conftest.py of the same name); the order is the order in which the tests need them
BUILDS = {
    "cpp_build": lambda d: _devtools.cmake_build(ROOT / "cpp", d, {"FLEXCTL_BUILD_TESTS": "ON"}),
    "firmware_build": _firmware,
    "bench_build": _bench,  # after firmware_build: it reuses that build's cm4f/
    "package_build": _package,
    "examples_build": lambda d: _devtools.cmake_build(ROOT / "examples", d),
    # the same consumer through add_subdirectory(cpp): its one small program only
    "subdirectory_build": lambda d: _devtools.cmake_build(
        ROOT / "tests" / "cmake_consumer", d,
        {"FLEXCTL_CONSUMER": "subdirectory", "FLEXCTL_SOURCE_DIR": str(ROOT / "cpp")}),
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
# fixtures that ask for a build through request.getfixturevalue (after a check of their own, test_sanitizers.py)
INDIRECT = {"sanitize_build": "asan_build", "sanitize_module_build": "asan_module_build"}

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


def _start(name: str) -> concurrent.futures.Future:
    if name not in _FUTURES:
        _FUTURES[name] = _POOL.submit(_build, name)
    return _FUTURES[name]


def build_dir(name: str) -> Path:
    """The finished build ``name`` of BUILDS (started now if collection did not start it)."""
    try:
        return _start(name).result()
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"C++ build {name} failed:\n{(exc.output or '')[-6000:]}")


def run_of(name: str):
    """The result of RUNS[name] over its finished build (made now if the background thread did not make it)."""
    of, fn = RUNS[name]
    build = build_dir(of)
    return _RUN_RESULTS[name] if name in _RUN_RESULTS else fn(build)


def needs_build(item) -> list[str]:
    """The builds of BUILDS a collected test asks for, through its fixtures (directly or through other fixtures)."""
    names = [INDIRECT.get(f, f) for f in getattr(item, "fixturenames", ())]
    return [n for n in BUILDS if n in names]


def rank(item) -> int:
    """0 for a test that needs no build, else 1 + the position in BUILDS of the last build it needs: sorting the
    session's tests by rank (stably) runs the pure-Python tests first and the others as their builds finish."""
    b = needs_build(item)
    return max(list(BUILDS).index(n) + 1 for n in b) if b else 0


def start_needed(items) -> None:
    """Start, in BUILDS order, every build the collected tests need, and note the RUNS they ask for."""
    _WANTED_RUNS.update(r for item in items for r in RUNS if r in getattr(item, "fixturenames", ()))
    needed = {n for item in items for n in needs_build(item)}
    for name in BUILDS:
        if name in needed:
            _start(name)
