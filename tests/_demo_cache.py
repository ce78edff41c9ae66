"""Each demo runs once per test session, through the command line (``--json --plot``), shared by every test
module that needs its published numbers or its plot (functools.lru_cache; no conftest fixture needed)."""

from __future__ import annotations

import atexit
import functools
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

_DIR = Path(tempfile.mkdtemp(prefix="flexctl-demos-"))
atexit.register(shutil.rmtree, _DIR, True)


def cli(*args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """``python -m flexctl ARGS`` in a subprocess, text stdout/stderr captured."""
    return subprocess.run([sys.executable, "-m", "flexctl", *args], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, timeout=timeout)


@functools.lru_cache(maxsize=None)
def run(name: str) -> tuple[dict, Path, str]:
    """(metrics, plot file, stderr) of ``python -m flexctl demo NAME --json --plot DIR/NAME.png``, run once."""
    png = _DIR / f"{name}.png"
    out = cli("demo", name, "--json", "--plot", str(png))
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout), png, out.stderr  # stdout must be exactly one JSON object


def metrics(name: str) -> dict:
    """The demo's published numbers (a fresh copy: tests cannot disturb each other)."""
    return json.loads(json.dumps(run(name)[0]))


def plot(name: str) -> Path:
    """The plot the demo wrote in the same run."""
    return run(name)[1]
