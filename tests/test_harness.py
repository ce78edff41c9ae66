"""The pure-Python harness: the generic sweep, the package's public surface, and the guards over the checkout's
comments and docs (no transcript of a paper, no citation of a file that does not exist)."""

from __future__ import annotations

import ast
import importlib
import io
import re
import tokenize
from pathlib import Path

import numpy as np
import pytest

from flexctl import sweep


# -- flexctl.sweep is generic ----------------------------------------------------------------------------------------
def test_sweep_does_not_import_a_demo():
    src = importlib.util.find_spec("flexctl.sweep").origin
    text = open(src).read()
    assert "demos" not in text.split('"""', 2)[2]  # no import of (or reference to) a demo outside the docstring
    assert not hasattr(sweep, "stiffness_sweep") and not hasattr(sweep, "K_GRID")


def test_grid_is_the_cartesian_product_with_results():
    calls = []

    def simulate(a, b):
        calls.append((a, b))
        return {"sum": a + b} if a else a * b

    rows = sweep.grid(simulate, {"a": [0, 1], "b": [10, 20, 30]}, progress=False)
    assert calls == [(0, 10), (0, 20), (0, 30), (1, 10), (1, 20), (1, 30)]
    assert rows[0] == {"a": 0, "b": 10, "result": 0}
    assert rows[-1] == {"a": 1, "b": 30, "sum": 31}
    with pytest.raises(ValueError, match="^parameters"):
        sweep.grid(simulate, {})
    with pytest.raises(ValueError, match="^parameters"):
        sweep.grid(simulate, {"a": []})
    with pytest.raises(TypeError, match="^simulate"):
        sweep.grid(None, {"a": [1]})


def test_stable_range_finds_and_refines_both_ends(capsys):
    lo_true, hi_true = 0.3, 12.0
    r = sweep.stable_range(lambda x: (lo_true <= x <= hi_true, -x), np.geomspace(0.1, 100.0, 16), 1.0,
                           rtol=0.01, progress=True, label="toy")
    lo, hi = r["stable_range"]
    assert lo_true <= lo <= lo_true * 1.011 and hi_true / 1.011 <= hi <= hi_true
    assert not r["open_low"] and not r["open_high"]
    assert r["brackets"]["low"][0] < lo_true <= r["brackets"]["low"][1]
    assert r["extra"][0] == -0.1
    assert r["runs"] > 16
    out, err = capsys.readouterr()
    assert out == "" and "toy" in err  # progress on stderr only


def test_stable_range_open_ends_linear_grid_and_errors():
    r = sweep.stable_range(lambda x: True, [-2.0, -1.0, 0.0, 1.0], 0.0, progress=False)
    assert r["stable_range"] == [-2.0, 1.0] and r["open_low"] and r["open_high"] and r["runs"] == 4
    r = sweep.stable_range(lambda x: x < 0.5, [-2.0, -1.0, 0.0, 1.0], 0.0, refine=True, rtol=1e-3, progress=False)
    assert 0.5 * (1 - 2e-3) <= r["stable_range"][1] < 0.5  # linear bisection on a grid through 0
    with pytest.raises(ValueError, match="^values"):
        sweep.stable_range(lambda x: True, [1.0, 0.5], 1.0)
    with pytest.raises(ValueError, match="^k: .*not stable"):
        sweep.stable_range(lambda x: x > 5, [1.0, 2.0, 10.0], 1.0, name="k")


def test_two_mass_specifics_live_in_the_demo():
    from flexctl.papers.demos import two_mass as tm

    for name in ("BOUND", "TAIL", "TOLERANCE", "K_GRID", "is_stable", "tail_error", "stiffness_sweep"):
        assert hasattr(tm, name), name


# -- the package's public surface ----------------------------------------------------------------------------------
def test_package_exports_the_core_classes():
    import flexctl
    from flexctl import _core

    from flexctl import ImpulseShaper, Result, Smcpe, Status, TimeOptimalTrajectory

    assert ImpulseShaper is _core.ImpulseShaper and Smcpe is _core.Smcpe
    assert TimeOptimalTrajectory is _core.TimeOptimalTrajectory
    assert Status is _core.Status and Result is _core.Result
    with pytest.raises(AttributeError):
        flexctl.no_such_name  # noqa: B018
    assert "dt" in flexctl.__doc__ and "Jalili & Olgac (1998)" in flexctl.__doc__


def test_dev_helpers_are_private():
    with pytest.raises(ImportError):
        importlib.import_module("flexctl.testing")
    from flexctl import _testing

    assert _testing.rng().integers(0, 2**31) == np.random.default_rng(_testing.SEED).integers(0, 2**31)


def test_no_citation_points_outside_the_repository():
    import flexctl

    root = Path(flexctl.__file__).parent
    for path in root.rglob("*.py"):
        text = path.read_text()
        assert "ALGORITHMS" + ".md" not in text, path
        assert "seed 00" not in text.lower(), path


# -- the checkout's comments and docs -------------------------------------------------------------------------------
SOURCE_SUFFIXES = {".py", ".hpp", ".cpp", ".h", ".c", ".md", ".txt", ".cmake", ".toml", ".pyi"}
NOT_SOURCES = {".git", "build", "docs", ".hypothesis", ".pytest_cache", "__pycache__", "_skbuild", "dist"}


def checkout_files(root: Path) -> list[Path]:
    """Every file of the checkout outside version control, build and cache directories."""
    return [p for p in sorted(root.rglob("*")) if p.is_file() and NOT_SOURCES.isdisjoint(p.relative_to(root).parts)
            and not any(part.endswith(".egg-info") for part in p.relative_to(root).parts)]


def source_files(root: Path) -> list[Path]:
    return [p for p in checkout_files(root) if p.suffix in SOURCE_SUFFIXES]


def literal_blocks_left_out(lines: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """The lines of a docstring without its reST literal blocks (the lines indented under one ending ``::``, as
    ``.. code-block:: cpp``) and doctest lines: example code, whose file names are the example's."""
    out, block = [], None
    for n, line in lines:
        indent = len(line) - len(line.lstrip())
        if block is not None and (not line.strip() or indent > block):
            continue
        block = indent if line.rstrip().endswith("::") or line.lstrip().startswith(".. code-block::") else None
        if not line.lstrip().startswith((">>>", "...")):
            out.append((n, line))
    return out


def prose(path: Path) -> list[tuple[int, str]]:
    """(line number, text) of what a file says rather than does: the comments and docstrings of Python, the
    comments of C/C++, CMake, TOML and text files, a Markdown file's text outside its code blocks."""
    text = path.read_text(errors="replace")
    lines = text.splitlines()
    if path.suffix in (".py", ".pyi"):
        out = [(tok.start[0], tok.string) for tok in tokenize.generate_tokens(io.StringIO(text).readline)
               if tok.type == tokenize.COMMENT]
        for node in ast.walk(ast.parse(text)):
            body = getattr(node, "body", None)
            if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                    and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                out += literal_blocks_left_out(
                    [(n, lines[n - 1]) for n in range(body[0].lineno, body[0].end_lineno + 1)])
        return out
    if path.suffix in (".hpp", ".cpp", ".h", ".c"):
        return [(text.count("\n", 0, m.start()) + 1 + k, part)
                for m in re.finditer(r"//[^\n]*|/\*.*?\*/", text, re.S) for k, part in enumerate(m.group().split("\n"))]
    if path.suffix == ".md":
        out, fenced = [], False
        for n, line in enumerate(lines, 1):
            fenced ^= line.lstrip().startswith("```")
            if not fenced and not line.startswith(("    ", "\t")) and not line.lstrip().startswith("```"):
                out.append((n, line))
        return out
    return [(n, line[line.index("#"):]) for n, line in enumerate(lines, 1) if "#" in line]


def test_no_source_points_at_a_transcript_of_a_paper(root):
    """Comments, docstrings and docs cite the papers (authors, year, equation), never a transcript of them or a
    file outside the repository: every source and text file of the checkout."""
    banned = re.compile(r"\b" + "O" + r"CR\b|" + "ALGORITHMS" + r"\.md|shared/" + "seeds")
    found = []
    for path in source_files(root):
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if banned.search(line):
                found.append(f"{path.relative_to(root)}:{n}: {line.strip()[:80]}")
    assert not found, "\n".join(found)


# a file named in prose: a path (with a slash) or a bare name ending .md, .hpp, .cpp or .py; not a dotted Python name
# (flexctl.export.cpp is a function), nor a URL, nor a pattern (<stem>.hpp, *.py, {name}.cpp)
CITED = re.compile(r"(?<![\w./<>{}*$-])((?:[\w-]+/)*[\w-]+\.(?:md|hpp|cpp|py))(?![\w/(<{-])")
PLACEHOLDERS = {"NAME", "NN_name"}  # examples/NN_name.cpp, python/bindings/NAME.cpp: one per example, per controller


def generated_names(files) -> set[str]:
    """The names of the files a CMake script of the checkout writes into its build tree (file(WRITE ...),
    file(CONFIGURE OUTPUT ...)): a comment may cite them by name."""
    pattern = re.compile(r"file\(\s*(?:WRITE|CONFIGURE\s+OUTPUT)\s+\S*?([\w.-]+\.(?:hpp|cpp|h|py|md))\b")
    return {m.group(1) for p in files if p.name == "CMakeLists.txt" or p.suffix == ".cmake"
            for m in pattern.finditer(p.read_text(errors="replace"))}


def test_every_cited_file_exists(root):
    """A path named in a comment, docstring or doc names a file of the checkout (relative to the root, to the
    citing file, or the tail of a path in the checkout: flexctl/status.hpp); a bare file name, a file somewhere in
    it (status.hpp)."""
    files = checkout_files(root)
    names = {p.name for p in files} | generated_names(files)
    paths = {p.relative_to(root).as_posix() for p in files}
    found, checked = [], 0
    for path in source_files(root):
        for n, text in prose(path):
            for cited in CITED.findall(text):
                checked += 1
                if PLACEHOLDERS & {Path(part).stem for part in cited.split("/")}:
                    continue
                if "/" in cited:
                    ok = (cited in paths or (path.parent / cited).is_file()
                          or any(p.endswith("/" + cited) for p in paths))
                else:
                    ok = cited in names
                if not ok:
                    found.append(f"{path.relative_to(root)}:{n}: {cited}")
    assert checked > 100  # the checkout cites some 300 files: a pattern that finds none would pass vacuously
    assert found == [], "\n".join(found)


# -- the simulation harness rejects non-finite results ------------------------------------------------------------
def test_sim_rejects_non_finite_results():
    from flexctl import sim
    from flexctl.papers.plants import TwoMass

    with pytest.raises(ValueError, match="^dt:"):
        sim.time_vector(10, 1e308)
    assert sim.time_vector(1, 1e308).tolist() == [0.0]
    with pytest.raises(ValueError, match="^dt:"):
        sim.run_linear(TwoMass(), np.ones(3), 1e100)
    with pytest.raises(ValueError, match="^u:"):
        sim.run_linear(TwoMass(), np.full(3, 1e308), 1e3)
    assert np.all(np.isfinite(sim.run_linear(TwoMass(), np.ones(3), 1e-3)))
