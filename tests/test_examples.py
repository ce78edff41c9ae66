"""The numbered examples: every examples/NN_name.cpp has its examples/NN_name.py twin, both run, and they print the
same lines with the same numbers (the C++ is the core _core binds, so they agree to the last printed digit but for
libm's sin/exp/sqrt, an ulp or so apart)."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
from contract import example_of

from flexctl import _core

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NAMES = sorted(p.stem for p in EXAMPLES.glob("[0-9][0-9]_*.cpp"))
_NUMBER = re.compile(r"=([^\s]+)")


def test_examples_are_numbered_and_mirrored():
    assert NAMES, "no examples"
    assert sorted(p.stem for p in EXAMPLES.glob("[0-9][0-9]_*.py")) == NAMES
    assert [int(n[:2]) for n in NAMES] == list(range(1, len(NAMES) + 1))


def _parse(text: str) -> list[tuple[str, list[float]]]:
    """Each line as (its keys, its numbers)."""
    out = []
    for line in text.strip().splitlines():
        keys = re.sub(_NUMBER, "=", line)
        out.append((keys, [float(v) for v in _NUMBER.findall(line)]))
    return out


def test_every_controller_has_its_example_pair():
    """examples/NN_<stem>.cpp and .py for every controller of the registry (what each shows: its core tests)."""
    for stem, _ in _core.CONTROLLERS:
        assert example_of(stem) in NAMES


@pytest.mark.slow  # the examples' C++ build
@pytest.mark.parametrize("name", NAMES)
def test_cpp_and_python_print_the_same_numbers(examples_build, name):
    cpp = subprocess.run([str(examples_build / name)], capture_output=True, text=True, timeout=300)
    assert cpp.returncode == 0, cpp.stdout + cpp.stderr
    py = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py")], capture_output=True, text=True, timeout=300)
    assert py.returncode == 0, py.stderr
    a, b = _parse(cpp.stdout), _parse(py.stdout)
    assert [k for k, _ in a] == [k for k, _ in b], (cpp.stdout, py.stdout)
    assert len(a) >= 3
    for (keys, x), (_, y) in zip(a, b):
        for u, v in zip(x, y):
            assert math.isclose(u, v, rel_tol=1e-9, abs_tol=1e-12), (name, keys, u, v)
