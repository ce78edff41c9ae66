"""The CMake package: ``cmake --install`` of cpp/ gives the headers and flexctlConfig.cmake (+ version file), and a
firmware project outside the tree builds against flexctl::flexctl both ways, find_package after the install
(conftest's ``package_build``) and add_subdirectory(cpp) (``subdirectory_build``): tests/cmake_consumer."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

import flexctl
from flexctl import _devtools

ROOT = Path(__file__).resolve().parents[1]


def test_cmake_project_version_is_the_python_version():
    text = (ROOT / "cpp" / "CMakeLists.txt").read_text()
    m = re.search(r"project\(flexctl_core VERSION (\S+)", text)
    assert m and m.group(1) == flexctl.__version__


@pytest.mark.slow
def test_install_holds_every_header_and_the_package_files(package_build):
    prefix = package_build / "prefix"
    headers = sorted(p.name for p in (ROOT / "cpp" / "include" / "flexctl").glob("*.hpp"))
    assert sorted(p.name for p in (prefix / "include" / "flexctl").glob("*.hpp")) == headers
    pkg = next(prefix.glob("lib*/cmake/flexctl"))
    for f in ("flexctlConfig.cmake", "flexctlConfigVersion.cmake", "flexctlTargets.cmake", "FlexctlEigen.cmake"):
        assert (pkg / f).is_file(), f
    # relocatable: nothing in the package names the source tree
    for f in pkg.iterdir():
        assert str(ROOT) not in f.read_text(), f.name


@pytest.mark.slow
def test_find_package_consumer_runs(package_build):
    out = subprocess.run([str(package_build / "consumer" / "consumer")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    # found through the installed package, with its version; the trajectory of D=1, I=2, M=1 lasts 2 sqrt(2) s
    assert out.stdout.startswith(f"flexctl={flexctl.__version__} duration=2.828")


@pytest.mark.slow
def test_add_subdirectory_consumer_runs(subdirectory_build):
    out = subprocess.run([str(subdirectory_build / "consumer")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("flexctl=subdirectory duration=2.828")
    # a subproject does not install flexctl unless asked (FLEXCTL_INSTALL defaults to top level only)
    cache = (subdirectory_build / "CMakeCache.txt").read_text()
    assert "FLEXCTL_INSTALL:BOOL=OFF" in cache


@pytest.mark.slow
@pytest.mark.parametrize("wanted, found", [("0.1", True), (flexctl.__version__, True), ("1.0", False), ("99", False)])
def test_version_file_accepts_only_compatible_requests(package_build, tmp_path, wanted, found):
    """SameMajorVersion: a project asking for a newer major version does not take this one (no compiler run)."""
    (tmp_path / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.18)\nproject(v LANGUAGES NONE)\n"
        f"find_package(flexctl {wanted} CONFIG)\nif(NOT flexctl_FOUND)\n  message(FATAL_ERROR \"not found\")\nendif()\n"
        "message(STATUS \"flexctl_VERSION=${flexctl_VERSION}\")\n")
    cmd = [_devtools.tool("cmake"), "-S", str(tmp_path), "-B", str(tmp_path / "b"),
           f"-DCMAKE_PREFIX_PATH={package_build / 'prefix'}"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert (out.returncode == 0) == found, out.stdout + out.stderr
    if found:
        assert f"flexctl_VERSION={flexctl.__version__}" in out.stdout
