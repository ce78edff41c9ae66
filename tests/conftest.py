"""Shared fixtures and hooks: the repository root, the hypothesis profile, and the once-per-session C++ builds,
made by tests/_builds.py (this file only delegates to it).

The slow tier (``python -m pytest -m slow``; ``python -m pytest`` deselects it, pyproject's addopts) is the tests
marked ``slow`` where they stand (``@pytest.mark.slow``, a module's ``pytestmark``, or ``pytest.param(...,
marks=pytest.mark.slow)``): every test that needs a C++ build (the hook below refuses one without the mark), the
demos and reproductions run end to end, the long runs. What stays is the developer loop: every registry row's
contract (invalid configurations, statuses, determinism), fault semantics and core == reference per core class, the
closed forms and the hypothesis tests.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

# One BLAS thread (before numpy loads): the suite runs beside the background C++ builds, where OpenBLAS's own
# threads only contend for the cores (a 120 x 120 eigh ran 100 times slower with two busy threads).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

import _builds  # noqa: E402

settings.register_profile("flexctl", deadline=None, derandomize=True, database=None, print_blob=True)
settings.load_profile("flexctl")


@pytest.fixture(scope="session")
def root() -> Path:
    return _builds.ROOT


@pytest.hookimpl(tryfirst=True)  # before the mark plugin's -m deselection reads the markers
def pytest_collection_modifyitems(session, config, items):
    """Tests that need a C++ build run last, in the order the builds finish (_builds.rank), so the pure-Python
    tests run while the background thread compiles; the order within each group is kept. A test that needs a
    build is in the slow tier and must say so where it stands: one without the mark is a usage error."""
    unmarked = [f"{item.nodeid} (needs {', '.join(_builds.needs_build(item))})" for item in items
                if _builds.needs_build(item) and item.get_closest_marker("slow") is None]
    if unmarked:
        raise pytest.UsageError("tests that need a C++ build are slow tests: mark them @pytest.mark.slow (or the "
                                "module's pytestmark) where they stand:\n  " + "\n  ".join(unmarked))
    items[:] = sorted(items, key=_builds.rank)  # stable


def pytest_collection_finish(session):
    if not session.config.option.collectonly:  # nothing runs: no build
        _builds.start_needed(session.items)


@pytest.fixture(scope="session")
def cpp_build() -> Path:
    """cpp/ configured with FLEXCTL_BUILD_TESTS=ON and built (tests + strict header checks)."""
    return _builds.build_dir("cpp_build")


@pytest.fixture(scope="session")
def bench_build() -> Path:
    """bench/ built (the native benchmark bench_flexctl); bench/run.py --build reuses it."""
    return _builds.build_dir("bench_build")


@pytest.fixture(scope="session")
def firmware_build() -> Path:
    """cpp/examples built for the host (host/) and, when the tools exist, the Cortex-M4F (cm4f/)."""
    return _builds.build_dir("firmware_build")


@pytest.fixture(scope="session")
def package_build() -> Path:
    """cpp/ installed (prefix/), the consumer built by find_package (consumer/), the exported headers (gen/)."""
    return _builds.build_dir("package_build")


@pytest.fixture(scope="session")
def examples_build() -> Path:
    """examples/ built (one program per NN_name.cpp)."""
    return _builds.build_dir("examples_build")


@pytest.fixture(scope="session")
def subdirectory_build() -> Path:
    """tests/cmake_consumer built with add_subdirectory(cpp)."""
    return _builds.build_dir("subdirectory_build")


@pytest.fixture(scope="session")
def asan_build() -> Path:
    """The same tests under ASan + UBSan (FLEXCTL_SANITIZE=ON), flexctl_tests only."""
    return _builds.build_dir("asan_build")


@pytest.fixture(scope="session")
def asan_module_build() -> Path:
    """The extension _core under ASan + UBSan (FLEXCTL_SANITIZE_MODULE=ON), _core only."""
    return _builds.build_dir("asan_module_build")


@pytest.fixture(scope="session")
def qemu_run(firmware_build) -> tuple[subprocess.CompletedProcess, Path]:
    """cpp/firmware/run_qemu.py --require --json over firmware_build: the process and the JSON report (RUNS)."""
    return _builds.run_of("qemu_run")


@pytest.fixture(scope="session")
def bench_quick_run(bench_build) -> tuple[subprocess.CompletedProcess, Path]:
    """bench/run.py --quick over bench_build: the process and the directory of its outputs (RUNS)."""
    return _builds.run_of("bench_quick_run")


@pytest.fixture(scope="session")
def cpp_test_run(cpp_build) -> subprocess.CompletedProcess:
    """The C++ test binary, run once per session (its output is read by several tests)."""
    return subprocess.run([str(cpp_build / "tests" / "flexctl_tests")], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=900)
