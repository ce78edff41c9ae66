"""The controllers tests/test_export.py exports, and their inputs: every contract-registry row (``contract.REGISTRY``),
the header's namespace ``x_<row id>``.

Used by tests/_builds.py's background ``package_build`` (it writes the headers, and the check program's blocks, before
compiling tests/cpp_export/export_check.cpp) and by the test (it feeds the same inputs to ``_core`` and to the
program). A new controller needs nothing here: its rows are exported, and each block is written from the row (the
step() arguments' shapes, a model exported alongside, realised taps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from contract import REGISTRY

from flexctl import _testing, export

STEPS = 400
SCALARS = ("double", "float")
#: export_check block (a contract row id) -> its row
BLOCKS = {r.id: r for r in REGISTRY}


def make(block: str):
    """A fresh configured ``_core`` instance of the block's row."""
    return BLOCKS[block].make("core")


def _arg(x) -> str:
    """The driver's type of one step() argument: Arg<R, C> for a (R,) or (R, C) array, Arg<0, 0> for a scalar."""
    shape = np.shape(x)
    if len(shape) > 2:
        raise ValueError(f"step argument of shape {shape}: no C++ counterpart in export_check")
    return "Arg<0, 0>" if not shape else f"Arg<{shape[0]}, {shape[1] if len(shape) == 2 else 1}>"


def _block(block: str) -> str:
    """The C++ function of one block (a template filled from the row): configure the exported controller (and its
    model), check realised taps, then drive() it on the step arguments read from stdin."""
    c, ns = make(block), f"x_{block}"
    form = export._form(c)
    cfg = "kConfig" if form.literal_config else "config()"
    args = step_args(block)[0]
    lines = [f"int b_{block}(long steps) {{", f"  static {ns}::Controller c;"]
    model = "nullptr"
    if form.model is not None:
        mcfg = "kModelConfig" if export._form(getattr(c, form.model)).literal_config else "model_config()"
        lines += [f"  static {ns}::Model model;", f"  if (!configure(model, {ns}::{mcfg})) return 2;"]
        model = "&model"
    lines.append(f"  if (!configure(c, {ns}::{cfg})) return 2;")
    if hasattr(c, "taps"):  # the taps the header states are the ones this core realised (weights printed first)
        lines.append(f"  if (!taps_match(c, {ns}::kTapCount, {ns}::kTapDelays)) return 4;")
    lines.append(f"  return drive<{ns}::Scalar{''.join(', ' + _arg(a) for a in args)}>(c, {model}, steps);")
    return "\n".join(lines) + "\n}\n"


def write_headers(gen: Path) -> Path:
    """gen/<scalar>/x_<block>.hpp for every block and Scalar, from flexctl.export.cpp, and gen/<scalar>/blocks.inc:
    the includes, one function per block and the table ``kBlocks`` that export_check.cpp's main() reads."""
    for scalar in SCALARS:
        d = gen / scalar
        d.mkdir(parents=True, exist_ok=True)
        for block in BLOCKS:
            (d / f"x_{block}.hpp").write_text(export.cpp(make(block), f"x_{block}", scalar=scalar))
        (d / "blocks.inc").write_text(
            "// Written by tests/_export_cases.py (write_headers): one block per contract row.\n"
            + "".join(f'#include "x_{b}.hpp"\n' for b in BLOCKS) + "\nnamespace {\n\n"
            + "\n".join(_block(b) for b in BLOCKS)
            + "\nconstexpr Block kBlocks[] = {\n" + "".join(f'    {{"{b}", b_{b}}},\n' for b in BLOCKS)
            + "};\n\n}  // namespace\n")
    return gen


def step_args(block: str, steps: int = STEPS) -> list[tuple]:
    """The positional arguments of each step() (the row's seeded inputs; () for a controller without inputs)."""
    row = BLOCKS[block]
    if row.inputs is None:
        return [()] * steps
    inp = row.inputs(_testing.rng(), steps)
    return [row.args(inp, i) for i in range(steps)]


def stdin_text(args: list[tuple]) -> str:
    """The arguments flattened row-major, one hex float a line (what export_check reads)."""
    return "".join(f"{float(v).hex()}\n" for a in args for x in a for v in np.ravel(np.asarray(x, dtype=np.float64)))


def core_outputs(block: str, args: list[tuple]) -> np.ndarray:
    """``_core``'s outputs over the run, flattened as export_check prints them (realised tap weights first)."""
    c = make(block)
    outs = [np.ravel(np.asarray(c.step(*a), dtype=np.float64)) for a in args]
    head = [np.asarray(c.taps[1], dtype=np.float64)] if hasattr(c, "taps") else []
    return np.concatenate(head + outs)
