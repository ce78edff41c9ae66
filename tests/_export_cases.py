"""The controllers tests/test_export.py exports, and their inputs: one contract-registry row per block of
tests/cpp_export/export_check.cpp (the block name is the header's namespace without ``x_``).

Used by tests/_builds.py's background ``package_build`` (it writes the headers before compiling the check program)
and by the test (it feeds the same inputs to ``_core`` and to the program). A new exportable controller: its
entry in flexctl.export.ENTRIES, a block here (name -> its contract row) and a block function in export_check.cpp.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from contract import REGISTRY

from flexctl import _testing, export

#: export_check block -> contract row id (one configured instance of every exportable class)
BLOCKS = {
    "shaper": "impulse_shaper",
    "smcpe": "smcpe_2x3",
    "trajectory": "time_optimal_trajectory_jerk",
    "mirror": "mirror_descent_ism_2_eps",
    "rlsmc": "repetitive_learning_smc_3x20",
    "preisach": "preisach",
    "cnia": "cnia",
    "state_feedback": "state_feedback_3x2x2",
    "state_feedback_clamped": "state_feedback_4",  # nu = ny = 1 given as vectors, u clamped to [-2, 2]
    "table": "command_table_5",  # end = hold: the last 100 steps hold row 299
    "table_repeat": "command_table_1_repeat",
}
STEPS = 400
SCALARS = ("double", "float")
_ROWS = {r.id: r for r in REGISTRY}


def make(block: str):
    """A fresh configured ``_core`` instance of the block's row."""
    return _ROWS[BLOCKS[block]].make("core")


def write_headers(gen: Path) -> Path:
    """gen/<scalar>/x_<block>.hpp for every block and Scalar, from flexctl.export.cpp."""
    for scalar in SCALARS:
        d = gen / scalar
        d.mkdir(parents=True, exist_ok=True)
        for block in BLOCKS:
            (d / f"x_{block}.hpp").write_text(export.cpp(make(block), f"x_{block}", scalar=scalar))
    return gen


def step_args(block: str, steps: int = STEPS) -> list[tuple]:
    """The positional arguments of each step() (the row's seeded inputs; () for the trajectory)."""
    row = _ROWS[BLOCKS[block]]
    if row.inputs is None:
        return [()] * steps
    inp = row.inputs(_testing.rng(), steps)
    return [row.args(inp, i) for i in range(steps)]


def stdin_text(args: list[tuple]) -> str:
    """The arguments flattened row-major, one hex float a line (what export_check reads)."""
    return "".join(f"{float(v).hex()}\n" for a in args for x in a for v in np.ravel(np.asarray(x, dtype=np.float64)))


def core_outputs(block: str, args: list[tuple]) -> np.ndarray:
    """``_core``'s outputs over the run, flattened as export_check prints them (the shaper's tap weights first)."""
    c = make(block)
    outs = [np.ravel(np.asarray(c.step(*a), dtype=np.float64)) for a in args]
    head = [np.asarray(c.taps[1], dtype=np.float64)] if block == "shaper" else []
    return np.concatenate(head + outs)
