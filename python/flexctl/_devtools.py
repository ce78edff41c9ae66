"""Configure/build CMake projects of a source checkout (used by the tests and bench/run.py).

Uses the cmake and ninja of the running Python environment when installed there (``pip install
.[test]``), and points the Eigen search at that environment's cmeel-eigen.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path


def tool(name: str) -> str | None:
    """Path of ``name`` next to this interpreter, else on PATH."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    return shutil.which(name)


def cmake_build(source: Path, build: Path, options: dict[str, str] | None = None,
                build_type: str = "Release", targets: list[str] | None = None,
                prefix_path: list[Path] | None = None) -> Path:
    """Configure and build ``source`` into ``build``; raises CalledProcessError with the log on failure.
    ``prefix_path``: more CMAKE_PREFIX_PATH entries (searched first, e.g. an install prefix)."""
    cmake = tool("cmake")
    if cmake is None:
        raise FileNotFoundError("cmake not found: pip install cmake (it is in flexctl[test])")
    args = [cmake, "-S", str(source), "-B", str(build), f"-DCMAKE_BUILD_TYPE={build_type}",
            f"-DPython_EXECUTABLE={sys.executable}",
            "-DCMAKE_PREFIX_PATH=" + ";".join([*(str(p) for p in prefix_path or ()),
                                               *sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})])]
    ninja = tool("ninja")
    if ninja and not (build / "CMakeCache.txt").exists():
        args += ["-G", "Ninja", f"-DCMAKE_MAKE_PROGRAM={ninja}"]
    for k, v in (options or {}).items():
        args.append(f"-D{k}={v}")
    env = dict(os.environ)
    _run(args, env)
    cmd = [cmake, "--build", str(build), "--parallel", str(os.cpu_count() or 2)]
    for t in targets or []:
        cmd += ["--target", t]
    _run(cmd, env)
    return build


def cmake_install(build: Path, prefix: Path) -> Path:
    """``cmake --install build --prefix prefix``; returns the prefix."""
    cmake = tool("cmake")
    if cmake is None:
        raise FileNotFoundError("cmake not found: pip install cmake (it is in flexctl[test])")
    _run([cmake, "--install", str(build), "--prefix", str(prefix)], dict(os.environ))
    return prefix


def _run(cmd: list[str], env: dict[str, str]) -> None:
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, cmd, output=proc.stdout)
