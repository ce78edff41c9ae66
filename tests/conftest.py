"""Shared fixtures: the repository root and the once-per-session C++ builds.

The C++ builds (the test binary with the embedded flags, and the same binary under ASan + UBSan) start in
one background thread as soon as collection shows a test needs them, so they compile while the pure-Python
tests run; a fixture waits for its build only when its first test comes.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

from flexctl import _devtools

ROOT = Path(__file__).resolve().parents[1]

settings.register_profile("flexctl", deadline=None, derandomize=True, database=None, print_blob=True)
settings.load_profile("flexctl")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


# name -> (CMake options, build type, targets) of each C++ build a fixture can ask for
BUILDS = {
    "cpp_build": ({"FLEXCTL_BUILD_TESTS": "ON"}, "Release", None),
    # -O1 without debug info: ASan + UBSan instrumentation of the Eigen templates compiles several times
    # slower at -O2 -g; -O1 keeps the soak quick and reports still name the functions
    "asan_build": ({"FLEXCTL_BUILD_TESTS": "ON", "FLEXCTL_SANITIZE": "ON",
                        "CMAKE_CXX_FLAGS_RELEASE": "-O1 -DNDEBUG"}, "Release", ["flexctl_tests"]),
}
_POOL = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="flexctl-build")
_FUTURES: dict[str, concurrent.futures.Future] = {}


def _build(name: str) -> Path:
    options, build_type, targets = BUILDS[name]
    build = Path(tempfile.mkdtemp(prefix=f"flexctl-{name}-"))
    atexit.register(shutil.rmtree, build, True)
    return _devtools.cmake_build(ROOT / "cpp", build, options, build_type=build_type, targets=targets)


def _start(name: str) -> concurrent.futures.Future:
    if name not in _FUTURES:
        _FUTURES[name] = _POOL.submit(_build, name)
    return _FUTURES[name]


# fixtures that ask for a build through request.getfixturevalue (after a check of their own)
_INDIRECT = {"sanitize_build": "asan_build"}


def pytest_collection_finish(session):
    names = {f for item in session.items for f in getattr(item, "fixturenames", ())}
    needed = {_INDIRECT.get(f, f) for f in names} & set(BUILDS)
    for name in BUILDS:  # in this order: the plain build is needed first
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
def asan_build() -> Path:
    """The same tests under ASan + UBSan (FLEXCTL_SANITIZE=ON), flexctl_tests only."""
    return build_dir("asan_build")


@pytest.fixture(scope="session")
def cpp_test_run(cpp_build) -> subprocess.CompletedProcess:
    """The C++ test binary, run once per session (its output is read by several tests)."""
    return subprocess.run([str(cpp_build / "tests" / "flexctl_tests")], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=900)
