"""Shared fixtures: the repository root and a once-per-session C++ test build."""

from __future__ import annotations

import subprocess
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


@pytest.fixture(scope="session")
def cpp_build(tmp_path_factory) -> Path:
    """cpp/ configured with FLEXCTL_BUILD_TESTS=ON and built (tests + strict header checks)."""
    build = tmp_path_factory.mktemp("cpp-build")
    try:
        _devtools.cmake_build(ROOT / "cpp", build, {"FLEXCTL_BUILD_TESTS": "ON"})
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"C++ build failed:\n{exc.output[-6000:]}")
    return build


@pytest.fixture(scope="session")
def cpp_test_run(cpp_build) -> subprocess.CompletedProcess:
    """The C++ test binary, run once per session (its output is read by several tests)."""
    return subprocess.run([str(cpp_build / "tests" / "flexctl_tests")], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=900)
