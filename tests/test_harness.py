"""The pure-Python harness: the generic sweep, the trajectory twin's rejections, the package's public surface."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from flexctl import sweep
from flexctl.trajectory import TimeOptimal, TimeOptimalTrajectory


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
    from flexctl.demos import two_mass as tm

    for name in ("BOUND", "TAIL", "TOLERANCE", "K_GRID", "is_stable", "tail_error", "stiffness_sweep"):
        assert hasattr(tm, name), name


# -- the trajectory twin: DECIDED rejections -----------------------------------------------------------------------
def test_twin_is_renamed_and_aliased():
    assert TimeOptimal is TimeOptimalTrajectory
    assert TimeOptimalTrajectory(1.0, 1.0, 1.0).duration == pytest.approx(2.0)
    assert repr(TimeOptimalTrajectory(1.0, 1.0, 1.0)).startswith("TimeOptimalTrajectory(")


@pytest.mark.parametrize("kw, name", [
    (dict(distance=1.0, inertia=1e300, u_max=1e-300), "u_max"),  # a underflows to 0
    (dict(distance=1.0, inertia=1.0, u_max=1e-310), "u_max"),  # a subnormal
    (dict(distance=1.0, inertia=1e-300, u_max=1e300, gamma=1e-10), "u_max"),  # a overflows
    (dict(distance=1.0, inertia=1e-200, u_max=1.0, gamma=1e-200), "u_max"),  # gamma * inertia underflows to 0
    # individually valid, the plan does not reproduce the move (positions 1e68 x D before the fix)
    (dict(distance=1e-300, inertia=3.79e145, u_max=2.77e152, gamma=2.9e-122, jerk_max=1.797e308), "distance"),
    (dict(distance=math.nan, inertia=1.0, u_max=1.0), "distance"),
    (dict(distance=1.0, inertia=0.0, u_max=1.0), "inertia"),
    (dict(distance=1.0, inertia=1.0, u_max=math.inf), "u_max"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, gamma=-1.0), "gamma"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, jerk_max=0.0), "jerk_max"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, dt=0.0), "dt"),
    (dict(distance=1.0, inertia=1.0, u_max=1.0, dt=math.nan), "dt"),
])
def test_twin_rejections_name_the_field(kw, name):
    with pytest.raises(ValueError, match="^" + name + ":") as exc:
        TimeOptimalTrajectory(**kw)
    assert exc.value.field == name
    if name == "u_max" and "inertia" in kw and kw["u_max"] < math.inf:
        assert "u_max / (gamma * inertia) must be a normal finite number" in str(exc.value)
    if name == "distance" and math.isfinite(kw["distance"]):
        assert "not representable at this scale" in str(exc.value)


def test_twin_accepts_extreme_but_representable_moves():
    for kw in (dict(distance=0.0, inertia=1e300, u_max=1e-300, gamma=0.0), dict(distance=-1e-300, inertia=1.0,
               u_max=1.0), dict(distance=1e300, inertia=1.0, u_max=1.0, jerk_max=1e-3), dict(distance=2.0, inertia=1.0,
               u_max=1.0, gamma=0.0, jerk_max=4.0), dict(distance=1.0, inertia=1.0, u_max=1.0, dt=1e-3)):
        p = TimeOptimalTrajectory(**kw)
        s = p.sample(np.linspace(0.0, p.duration, 101))
        assert np.all(np.isfinite(s))
        assert np.all(np.abs(s[:, 0]) <= abs(kw["distance"]) * (1 + 1e-9))
    assert TimeOptimalTrajectory(1.0, 1.0, 1.0, dt=1e-3).dt == 1e-3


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
    from pathlib import Path

    import flexctl

    root = Path(flexctl.__file__).parent
    for path in root.rglob("*.py"):
        text = path.read_text()
        assert "ALGORITHMS" + ".md" not in text, path
        assert "seed 00" not in text.lower(), path


def test_no_source_points_at_a_transcript_of_a_paper(root):
    """Comments, docstrings and docs cite the papers (authors, year, equation), never a transcript of them or a
    file outside the repository: every source and text file of the checkout."""
    import re

    banned = re.compile(r"\b" + "O" + r"CR\b|" + "ALGORITHMS" + r"\.md|shared/" + "seeds")
    suffixes = {".py", ".hpp", ".cpp", ".h", ".c", ".md", ".txt", ".cmake", ".toml", ".pyi"}
    found = []
    for path in root.rglob("*"):
        rel = path.relative_to(root)
        if rel.parts[0] in (".git", "build", "docs") or path.suffix not in suffixes or not path.is_file():
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if banned.search(line):
                found.append(f"{rel}:{n}: {line.strip()[:80]}")
    assert not found, "\n".join(found)


# -- the simulation harness rejects non-finite results ------------------------------------------------------------
def test_sim_rejects_non_finite_results():
    from flexctl import sim
    from flexctl.plants import TwoMass

    with pytest.raises(ValueError, match="^dt:"):
        sim.time_vector(10, 1e308)
    assert sim.time_vector(1, 1e308).tolist() == [0.0]
    with pytest.raises(ValueError, match="^dt:"):
        sim.run_linear(TwoMass(), np.ones(3), 1e100)
    with pytest.raises(ValueError, match="^u:"):
        sim.run_linear(TwoMass(), np.full(3, 1e308), 1e3)
    assert np.all(np.isfinite(sim.run_linear(TwoMass(), np.ones(3), 1e-3)))
