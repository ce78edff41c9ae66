"""The numbered examples: every examples/NN_name.cpp has its examples/NN_name.py twin, both run, and they print the
same lines with the same numbers (the C++ is the core _core binds, so they agree to the last printed digit but for
libm's sin/exp/sqrt, an ulp or so apart)."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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


def _values(text: str) -> dict[str, list[float]]:
    """key -> its values over the lines, in order."""
    out: dict[str, list[float]] = {}
    for k, val in re.findall(r"(\w+)=([^\s]+)", text):
        out.setdefault(k, []).append(float(val))
    return out


# what each example shows, checked on the Python twin's output (the C++ prints the same numbers)
SHOWS = {
    "01_shaper": lambda v: v["taps"] == [5] and v["y"][-1] == 1.0 and abs(sum(v["amplitude"]) - 1) < 1e-12,
    "02_smcpe": lambda v: abs(v["final_error"][0]) < 1e-4 and v["peak_u"][0] <= 3.0,  # 25 % mass error
    "03_trajectory": lambda v: all(np.diff(v["x"]) > 0) and 0.99 < v["x"][-1] < 1.0 and v["v"][0] == 0.0,
    "04_mirror_descent": lambda v: max(abs(v["final_error0"][0]), abs(v["final_error1"][0])) < 5e-3,
    "05_repetitive_learning": lambda v: v["max_error"][-1] < 0.1 * v["max_error"][0],
    "06_preisach": lambda v: v["y"][0] == 0.5 and v["y"][-1] == -0.5 and v["memory"][-1] == 0,
    "07_cnia": lambda v: 0 < v["max_error"][0] <= v["tolerance"][0],
    # the actuator saturates, yet the observer fed the clamped u converges and the mass is regulated to rest
    "08_state_feedback": lambda v: v["peak_u"] == [20.0] and v["estimate_error"][0] == 1.0
    and v["final_estimate_error"][0] < 1e-12 and abs(v["final_x"][0]) < 1e-9,
    # hold: the 11 rows once, then the last row (done); repeat: row k mod 8
    "09_command_table": lambda v: v["x"][-4:] == [1.0] * 4 and v["done"] == [0] * 10 + [1] * 4
    and all(np.diff(v["x"]) >= 0) and v["y"][8:] == v["y"][:12] and max(v["y"]) == 1.0,
}


def test_every_example_states_what_it_shows():
    assert sorted(SHOWS) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_cpp_and_python_print_the_same_numbers(examples_build, name):
    cpp = subprocess.run([str(examples_build / name)], capture_output=True, text=True, timeout=300)
    assert cpp.returncode == 0, cpp.stdout + cpp.stderr
    py = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py")], capture_output=True, text=True, timeout=300)
    assert py.returncode == 0, py.stderr
    a, b = _parse(cpp.stdout), _parse(py.stdout)
    assert [k for k, _ in a] == [k for k, _ in b], (cpp.stdout, py.stdout)
    assert len(a) >= 3
    assert SHOWS[name](_values(py.stdout)), py.stdout
    for (keys, x), (_, y) in zip(a, b):
        for u, v in zip(x, y):
            assert math.isclose(u, v, rel_tol=1e-9, abs_tol=1e-12), (name, keys, u, v)
