"""The type stub of flexctl._core (python/flexctl/_core.pyi, shipped with py.typed): generated from the runtime by
``python -m flexctl._devtools stub``, up to date, consistent with the module (mypy's stubtest) and useful (mypy
accepts correct code and flags a wrong type)."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

import flexctl
from flexctl import _devtools

HERE = Path(__file__).resolve().parent
PACKAGE = Path(flexctl.__file__).resolve().parent


def _mypy_env() -> dict[str, str]:
    """Where mypy finds the stub: the imported package's directory (an installed package is found by PEP 561)."""
    env = dict(os.environ)
    site = {Path(p).resolve() for p in (sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"])}
    if PACKAGE.parent not in site:
        env["MYPYPATH"] = str(PACKAGE.parent)
    return env


def test_stub_and_marker_are_shipped():
    assert (PACKAGE / "py.typed").is_file()
    assert (PACKAGE / "_core.pyi").is_file()


def test_stub_is_up_to_date():
    assert (PACKAGE / "_core.pyi").read_text() == _devtools.core_stub(), \
        "python/flexctl/_core.pyi is out of date: python -m flexctl._devtools stub"


@pytest.mark.slow  # mypy's stubtest: 8-10 s, mypy's start-up
def test_stubtest_finds_no_inconsistency(tmp_path):
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "flexctl._core", "--allowlist",
                          str(HERE / "stubtest_allowlist.txt")], cwd=tmp_path, env=_mypy_env(),
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-6000:] + out.stderr[-2000:]


@pytest.mark.slow  # a mypy run over the stub: 8-10 s, mypy's start-up
def test_stub_types_check_real_code(tmp_path):
    src = tmp_path / "use.py"
    src.write_text(
        "import numpy as np\n"
        "from flexctl import _core, shaping\n"
        "s = _core.ImpulseShaper(shaping.zvd(3.0, 0.05), dt=1e-3, rounding='nearest')\n"
        "y: float = s.step(1.0)\n"
        "ys: np.ndarray = s.run(np.ones(4))\n"
        "cfg: _core.ImpulseShaper.Config = s.config\n"
        "n: int = cfg.count + s.delay_samples\n"
        "t = _core.TimeOptimalTrajectory(1.0, 2.0, 1.0, jerk_max=None)\n"
        "d: float = t.duration\n"
        "ok: bool = bool(_core.Smcpe.validate(_core.Smcpe.Config()))\n"
        "bad: str = s.step(1.0)\n")  # the one error
    out = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", str(tmp_path / "c"),
                          str(src)], cwd=tmp_path, env=_mypy_env(), capture_output=True, text=True, timeout=600)
    errors = [l for l in out.stdout.splitlines() if ": error:" in l]
    assert len(errors) == 1 and "use.py:11:" in errors[0] and "float" in errors[0], out.stdout
