"""flexctl.export.cpp: the C++ header of a tuned configuration, and the C++ controller configured from it.

The build (conftest's ``package_build``) writes a header per controller and Scalar (tests/_export_cases.py),
compiles tests/cpp_export/export_check.cpp against them as a firmware project would (the installed package,
-fno-exceptions -fno-rtti, static instances) and the tests run it on the same inputs as ``_core``: with
``scalar="double"`` every output of every step is bit for bit ``_core``'s.
"""

from __future__ import annotations

import math
import struct
import subprocess

import _export_cases as cases
import numpy as np
import pytest

from flexctl import _core, _testing, export, shaping


def _run(build, scalar: str, block: str) -> tuple[list[tuple], np.ndarray]:
    args = cases.step_args(block)
    exe = build / "consumer" / f"export_check_{scalar}"
    p = subprocess.run([str(exe), block, str(len(args))], input=cases.stdin_text(args), capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, (block, scalar, p.returncode, p.stdout[-2000:], p.stderr[-2000:])
    words = p.stdout.split()
    return args, np.array([struct.unpack(">d", bytes.fromhex(w))[0] for w in words], dtype=np.float64)


# -- the compiled headers -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("block", list(cases.BLOCKS))
def test_double_export_runs_bitwise_like_core(package_build, block):
    args, got = _run(package_build, "double", block)
    want = cases.core_outputs(block, args)
    assert got.shape == want.shape
    diff = np.flatnonzero(got.view(np.uint64) != want.view(np.uint64))
    assert diff.size == 0, f"{block}: first differing output #{diff[0]}: C++ {got[diff[0]]!r} _core {want[diff[0]]!r}"
    assert np.ptp(want) > 0, "a constant output would prove little"


@pytest.mark.parametrize("block", list(cases.BLOCKS))
def test_float_export_configures_and_tracks_the_double_run(package_build, block):
    args, got = _run(package_build, "float", block)
    want = cases.core_outputs(block, args)
    assert got.shape == want.shape and np.all(np.isfinite(got))
    # the same controller in float arithmetic from float-rounded numbers and inputs: close, not equal
    scale = np.max(np.abs(want))
    assert np.max(np.abs(got - want)) <= 1e-3 * scale, block
    assert not np.array_equal(got, want)


def test_exported_headers_state_what_the_build_compiled(package_build):
    text = (package_build / "gen" / "double" / "x_smcpe.hpp").read_text()
    assert "flexctl::Smcpe<Scalar, 2, 3>" in text and "using Scalar = double;" in text
    text = (package_build / "gen" / "float" / "x_shaper.hpp").read_text()
    assert "using Scalar = float;" in text and "inline constexpr Controller::Config kConfig" in text
    text = (package_build / "gen" / "double" / "x_state_feedback.hpp").read_text()
    assert "flexctl::StateFeedback<Scalar, 3, 2, 2>" in text and "inline Controller::Config config()" in text
    assert "kConfig" not in text  # Eigen members: not a literal type
    text = (package_build / "gen" / "float" / "x_table_repeat.hpp").read_text()
    assert "flexctl::CommandTable<Scalar, 37, 1>" in text and "c.end = flexctl::End::Repeat;" in text


# -- the source itself (no compiler) ------------------------------------------------------------------------------


def test_every_core_controller_has_an_entry():
    """A controller bound in _core (a class with a Config) is exportable: adding one means adding its entry."""
    bound = sorted(n for n in dir(_core) if isinstance(getattr(_core, n), type) and hasattr(getattr(_core, n), "Config"))
    assert bound == sorted(export.ENTRIES)


def test_literals_are_exact_hex_floats():
    gen = _testing.rng()
    values = np.concatenate([gen.standard_normal(200) * 10.0 ** gen.integers(-300, 300, 200),
                             [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.0, -0.1, 1e300]])
    for v in values:
        text = export.literal(v, "double")
        assert float.fromhex(text) == v and math.copysign(1, float.fromhex(text)) == math.copysign(1, v)
        f = float(np.float32(v)) if abs(v) < 3e38 else None
        if f is not None and math.isfinite(f):
            ftext = export.literal(v, "float")
            assert ftext.endswith("f") and float.fromhex(ftext[:-1]) == f
    assert export.literal(0.1, "double") == "0x1.999999999999ap-4"
    assert export.literal(0.1, "float") == "0x1.99999ap-4f"


def test_limits_and_infinities_become_numeric_limits():
    big = np.finfo(np.float64).max
    assert export.literal(big, "float") == "std::numeric_limits<Scalar>::max()"
    assert export.literal(-big, "double") == "std::numeric_limits<Scalar>::lowest()"
    assert export.literal(-math.inf, "float") == "-std::numeric_limits<Scalar>::infinity()"


def test_values_outside_float_are_refused_by_field():
    s = _core.ImpulseShaper([1.0, 1.0], [0.0, 0.01], dt=1e-3, y_max=1e39)
    text = export.cpp(s, "ok_in_double", scalar="double")
    assert "c.y_max = 0x1." in text
    with pytest.raises(ValueError, match=r"^y_max: .*outside the range of float"):
        export.cpp(s, "too_big", scalar="float")
    with pytest.raises(ValueError, match="^value: NaN"):
        export.literal(math.nan)


def test_bad_arguments_name_themselves():
    s = _core.ImpulseShaper(shaping.zv(5.0, 0.1), dt=1e-3)
    for bad in ("", "1abc", "a-b", "namespace", "flexctl", "x__y", "ünï", 3):
        with pytest.raises(ValueError, match="^name: "):
            export.cpp(s, bad)
    with pytest.raises(ValueError, match="^scalar: "):
        export.cpp(s, "ok", scalar="half")
    with pytest.raises(TypeError, match="^controller: "):
        export.cpp(shaping.zv(5.0, 0.1), "ok")


def test_command_table_rows_are_arrays_of_rows():
    t = _core.CommandTable([[1.0, 0.0], [-0.0, 0.25], [0.5, -2.0]], dt=1e-3)
    text = export.cpp(t, "t")
    assert "using Controller = flexctl::CommandTable<Scalar, 3, 2>;" in text
    assert "c.table[1][1] = 0x1.0p-2;" in text and "c.table[2][1] = -0x1.0p+1;" in text
    # Config{} is zeros: +0.0 is not written, -0.0 is (its bits are the Python value's)
    assert "c.table[0][1]" not in text and "c.table[1][0] = -0x0.0p+0;" in text
    assert "c.rows = 3;" in text and "c.end = flexctl::End::Hold;" in text and "width" not in text
    assert "inline constexpr Controller::Config kConfig = config();" in text


def test_python_none_and_enums_map_to_cpp():
    t = _core.TimeOptimalTrajectory(1.0, 2.0, 1.0)  # jerk_max None: no jerk limit, 0 in C++
    assert "c.jerk_max = 0x0.0p+0;" in export.cpp(t, "t")
    s = _core.ImpulseShaper([1.0, 1.0], [0.0, 0.0105], dt=1e-3, rounding="nearest")
    text = export.cpp(s, "s")
    assert "c.rounding = flexctl::DelayRounding::Nearest;" in text
    assert "constexpr int kTapDelays[kTapCount] = {0, 11};" in text
