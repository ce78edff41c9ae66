"""flexctl.export.cpp: the C++ header of a tuned configuration, and the C++ controller configured from it.

The build (``package_build``, tests/_builds.py) writes a header per controller and Scalar (tests/_export_cases.py),
compiles tests/cpp_export/export_check.cpp against them as a firmware project would (the installed package,
-fno-exceptions -fno-rtti, static instances) and the tests run it on the same inputs as ``_core``: with
``scalar="double"`` every output of every step is bit for bit ``_core``'s.
"""

from __future__ import annotations

import math
import re
import shutil
import struct
import subprocess
from pathlib import Path

import _export_cases as cases
import numpy as np
import pytest
from contract import CNIA_MODEL, REGISTRY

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


@pytest.mark.slow  # the exported headers compiled (package_build)
@pytest.mark.parametrize("block", list(cases.BLOCKS))
def test_double_export_runs_bitwise_like_core(package_build, block):
    args, got = _run(package_build, "double", block)
    want = cases.core_outputs(block, args)
    assert got.shape == want.shape
    diff = np.flatnonzero(got.view(np.uint64) != want.view(np.uint64))
    assert diff.size == 0, f"{block}: first differing output #{diff[0]}: C++ {got[diff[0]]!r} _core {want[diff[0]]!r}"
    assert np.ptp(want) > 0, "a constant output would prove little"


@pytest.mark.slow  # the exported headers compiled (package_build)
@pytest.mark.parametrize("block", list(cases.BLOCKS))
def test_float_export_configures_and_tracks_the_double_run(package_build, block):
    args, got = _run(package_build, "float", block)
    want = cases.core_outputs(block, args)
    assert got.shape == want.shape and np.all(np.isfinite(got))
    # the same controller in float arithmetic from float-rounded numbers and inputs: close, not equal
    scale = np.max(np.abs(want))
    assert np.max(np.abs(got - want)) <= 1e-3 * scale, block
    assert not np.array_equal(got, want)


@pytest.mark.slow  # the exported headers compiled (package_build)
def test_exported_headers_state_what_the_build_compiled(package_build):
    text = (package_build / "gen" / "double" / "x_smcpe_2x3.hpp").read_text()
    assert "flexctl::Smcpe<Scalar, 2, 3>" in text and "using Scalar = double;" in text
    text = (package_build / "gen" / "float" / "x_impulse_shaper.hpp").read_text()
    assert "using Scalar = float;" in text and "inline constexpr Controller::Config kConfig" in text
    text = (package_build / "gen" / "double" / "x_state_feedback_3x2x2.hpp").read_text()
    assert "flexctl::StateFeedback<Scalar, 3, 2, 2>" in text and "inline Controller::Config config()" in text
    assert "kConfig" not in text  # Eigen members: not a literal type
    text = (package_build / "gen" / "float" / "x_command_table_1_repeat.hpp").read_text()
    assert "flexctl::CommandTable<Scalar, 37, 1>" in text and "c.end = flexctl::End::Repeat;" in text


# -- the source itself (no compiler) ------------------------------------------------------------------------------


def test_every_core_controller_is_exported_from_the_registry():
    """A controller bound in _core (a class with a Config) is in the registry, and so exportable with no entry of
    its own: its header from its stem, the rest from its binding (every row's header is checked in the build)."""
    bound = sorted(n for n in dir(_core) if isinstance(getattr(_core, n), type) and hasattr(getattr(_core, n), "Config"))
    assert bound == sorted(cls.__name__ for _, cls in _core.CONTROLLERS)
    for stem, cls in _core.CONTROLLERS:
        row = next(r for r in REGISTRY if r.core is cls)
        text = export.cpp(row.make("core"), "axis1")
        assert f'#include "flexctl/{stem}.hpp"\n' in text and f"flexctl::{cls.__name__}<Scalar" in text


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


def test_negative_zero_in_an_everett_table_keeps_its_bits():
    """Issue 20: -0.0 entries of a Preisach table (below, on and above the diagonal) were dropped from the header,
    so Config{}'s +0.0 stood for them; each is now written, as the literal of its own bits."""
    e = np.array([[-0.0, -0.0, 0.0], [2.0, -0.0, -0.0], [3.0, 1.0, 0.0]])  # E_T = 3, every cell mass >= 0
    p = _core.Preisach(e, -1.0, 1.0)
    assert p.config.everett.tobytes() == e.tobytes()
    for scalar in ("double", "float"):
        text = export.cpp(p, "negzero", scalar=scalar)
        zero = export.literal(-0.0, scalar)
        assert zero.startswith("-") and math.copysign(1.0, float.fromhex(zero.rstrip("f"))) < 0
        for k in np.flatnonzero((e.ravel() == 0.0) & np.signbit(e.ravel())):
            assert f"c.everett[{k}] = {zero};" in text, (scalar, k)
        for k in np.flatnonzero((e.ravel() == 0.0) & ~np.signbit(e.ravel())):
            assert f"c.everett[{k}] =" not in text  # +0.0: Config{} already holds it
    assert "c.grid = 3;" in export.cpp(p, "negzero")


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_table_export_would_refuse_is_refused_at_configuration(bad):
    """Issue 20: NaN above the diagonal was accepted by the model and only refused by the export; now the model
    refuses it (naming everett), so every configured model exports."""
    e = np.array([[0.0, bad, 0.0], [2.0, 0.0, 0.0], [3.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match="^everett: "):
        _core.Preisach(e, -1.0, 1.0)
    e[0, 1] = 1e300  # finite junk above the diagonal is kept, and exported exactly
    text = export.cpp(_core.Preisach(e, -1.0, 1.0), "junk")
    assert f"c.everett[1] = {export.literal(1e300)};" in text


# -- namespace names (issue 20): every accepted name compiles, under -std=c++17 and -std=gnu++17 -----------------

#: The issue's names (NAN and INFINITY from <cmath>, main), every kind _name_problem refuses, names of the C and
#: POSIX libraries declared where the header is used, and ordinary names that must stay accepted (some next to a
#: refused one: too_big, tool, strain, sink, Matrix3d, config, Controller).
NAME_CORPUS = (
    "NAN INFINITY main HUGE_VAL EOF NULL BUFSIZ CHAR_BIT DBL_MAX INT_MAX EXIT_SUCCESS M_PI M_PIl P_tmpdir FP_NAN "
    "FLEXCTL_X EIGEN_X X AB1 linux unix namespace class and xor_eq requires co_await concept char8_t export "
    "x__y _x _Foo __z std std2 posix flexctl Eigen sin cosf sqrtl lgammaf128_r fabs abs div ldiv exp log tan erf "
    "nan nanf errno stdin stderr printf time tm timespec timeval clock signal raise setjmp memcpy strtod strtof128 "
    "isnan isinf toupper y0 j1 jn gamma random srandom select index rindex clone daylight timezone tzname signgam "
    "size_t uint8_t div_t fd_set u_int ushort va_list pthread_create sched_yield atomic_int f32addf64 "
    "axis_shaper x_shaper x Axis1 a1 shaper_zvd_2hz model config Controller Scalar kConfig Model too_big tool "
    "isolator strain sink cos_axis Matrix3d Vector flex stage_y time_base signal_path ok "
    # POSIX names declared at global scope by the system headers included before the exported one (SYSTEM_HEADERS)
    "environ kill tms read write open close pipe fork sleep alarm pause dup dup2 link unlink sync nice stat "
    "optarg optind opterr optopt getopt access chdir chown sbrk brk lseek fsync truncate getpid getuid execv "
    "execl sysconf pathconf ttyname isatty usleep sigaction umask mkdir rmdir chmod fchmod lstat fstat fcntl "
    "flock creat openat times si_pid st_mtime sigset tee lseek64 stat64 ttyname_r readlink fdatasync utime "
    # C17 7.3 <complex.h> names, g++ built-ins (an error under -Werror=builtin-declaration-mismatch), and neighbours
    "cabs cabsf conj conjl creal crealf cimagl csqrt cpowf cexpl carg cproj ctanh casinhf cargo conjure crealm").split()

#: Headers an embedded project includes before an exported one: the names they declare at global scope are refused
#: (flexctl.export.cpp's docstring), so every accepted name must compile after them too.
SYSTEM_HEADERS = ("unistd.h", "csignal", "sys/stat.h", "sys/times.h", "fcntl.h", "sys/types.h", "pthread.h",
                  "time.h", "cstdio", "cstdlib", "cstring", "utime.h")


def _random_names(n: int) -> list[str]:
    """Seeded short identifiers (2-4 characters, as likely as any to be a C library name: erf, j0, exp, ...)."""
    gen = _testing.rng()
    first, rest = "abcdefghijklmnopqrstuvwxyz", "abcdefghijklmnopqrstuvwxyz0123456789_"
    return ["".join([first[gen.integers(26)], *(rest[gen.integers(len(rest))] for _ in range(gen.integers(1, 4)))])
            for _ in range(n)]


def _eigen_include() -> Path:
    import sysconfig

    for root in sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}):
        p = Path(root) / "cmeel.prefix" / "include" / "eigen3"
        if (p / "Eigen" / "Core").is_file():
            return p
    return Path("/usr/include/eigen3")  # the system package (CMake's find_package finds the same)


def _compile_errors(build, headers: dict[str, str], std: str, tmp_path) -> dict[str, str]:
    """Compile one translation unit including every header (file -> text); the first error of each file."""
    d = tmp_path / std
    d.mkdir(parents=True)
    for f, text in headers.items():
        (d / f).write_text(text)
    (d / "all.cpp").write_text("".join(f"#include <{h}>\n" for h in SYSTEM_HEADERS)
                               + "".join(f'#include "{f}"\n' for f in headers) + "int main() { return 0; }\n")
    cxx = shutil.which("c++") or shutil.which("g++")
    assert cxx, "a C++ compiler is needed (the package build used one)"
    # -Werror=builtin-declaration-mismatch: a namespace named as a g++ built-in (cabs) warns by default, and a
    # firmware build with -Werror fails on it
    p = subprocess.run([cxx, f"-std={std}", "-fsyntax-only", "-fmax-errors=0", "-Werror=builtin-declaration-mismatch",
                        "-I", str(build / "prefix" / "include"),
                        "-I", str(_eigen_include()), str(d / "all.cpp")], capture_output=True, text=True, timeout=600)
    errors = {}
    for line in p.stderr.splitlines():
        m = re.match(r".*/(n\d+\.hpp):\d+:\d+: error: (.*)", line)
        if m:
            errors.setdefault(m.group(1), m.group(2))
    assert (p.returncode == 0) == (not errors), p.stderr[-3000:]
    return errors


@pytest.mark.slow  # the exported headers compiled (package_build)
@pytest.mark.parametrize("std", ["c++17", "gnu++17"])
def test_every_accepted_name_compiles_and_every_other_is_refused(package_build, std, tmp_path):
    corpus = sorted(set(NAME_CORPUS) | set(_random_names(300)))
    controllers = {"shaper": _core.ImpulseShaper(shaping.zv(5.0, 0.1), dt=1e-3),
                   "state_feedback": cases.make("state_feedback_3x2x2")}  # without and with <Eigen/Core>
    accepted = []
    for name in corpus:
        try:
            export.cpp(controllers["shaper"], name)
        except ValueError as exc:
            assert str(exc).startswith("name: "), (name, str(exc))
            with pytest.raises(ValueError, match="^name: "):
                export.cpp(controllers["state_feedback"], name)
            continue
        accepted.append(name)
    refused = set(corpus) - set(accepted)
    assert {"NAN", "INFINITY", "main", "linux", "sin", "std", "flexctl", "Eigen", "_Foo", "x__y",
            "read", "environ", "tms", "stat", "kill", "optarg", "si_pid", "cabs", "conjl", "crealf"} <= refused
    assert {"axis_shaper", "too_big", "tool", "Matrix3d", "config", "cargo", "conjure"} <= set(accepted)
    for kind, c in controllers.items():
        headers = {f"n{i}.hpp": export.cpp(c, name) for i, name in enumerate(accepted)}
        # the harness sees a bad name: the same header with its namespace renamed NAN does not compile
        headers["n999999.hpp"] = export.cpp(c, "probe_ok").replace("probe_ok", "NAN")
        errors = _compile_errors(package_build, headers, std, tmp_path / kind)
        assert set(errors) == {"n999999.hpp"}, {accepted[int(f[1:-4])]: e for f, e in errors.items()
                                                if f != "n999999.hpp"}


@pytest.mark.parametrize("name", ["NAN", "INFINITY", "main", "linux", "unix", "sin", "errno", "timezone", "size_t",
                                  "Eigen", "std", "posix", "_Foo", "_x", "x__y", "requires", "M_PIl", "lgammaf_r",
                                  "read", "write", "kill", "stat", "environ", "optarg", "sleep", "tms", "si_pid",
                                  "lseek64", "utime", "cabs", "conj", "crealf", "csqrtl", "cimag", "cpowl"])
def test_names_that_cannot_stand_as_a_namespace_are_refused(name):
    """Issue 20 (no compiler here; the slow test above compiles a corpus): macros and global names of the headers
    an exported header includes, keywords and reserved names are refused, naming ``name``."""
    s = _core.ImpulseShaper(shaping.zv(5.0, 0.1), dt=1e-3)
    with pytest.raises(ValueError, match=rf"^name: '{name}' cannot name the header's namespace: "):
        export.cpp(s, name)


# -- subclasses (second review): a class is found by the class object, never by the class's name -------------------

_KINDS = [cls.__name__ for _, cls in _core.CONTROLLERS]
_ROW_OF_KIND = {r.core.__name__: r for r in reversed(REGISTRY)}  # the first row of each class


def _subclass_instance(row, cls_name: str):
    """A configured instance of a Python subclass of ``row``'s core class named ``cls_name``."""
    sub = type(cls_name, (row.core,), {})
    if row.factory is None:
        return sub(**row.good)
    assert row.core is _core.Cnia  # the one row with a factory: Cnia takes its model first
    return sub(_core.Preisach(**CNIA_MODEL), **row.good)


@pytest.mark.parametrize("cls_name", ["MyController", *_KINDS])
@pytest.mark.parametrize("kind", sorted(_KINDS))
def test_a_subclass_of_any_controller_is_refused_whatever_its_name(kind, cls_name):
    """A subclass of each exportable class, named as no class, as its own base or as another class (before the fix
    a subclass named like an entry was looked up by that name), is refused naming ``controller``; the base class
    itself exports."""
    row = _ROW_OF_KIND[kind]
    assert export.cpp(row.make("core"), "axis1").startswith("// axis1: a ")
    with pytest.raises(TypeError, match=rf"^controller: expected one of flexctl\._core\..* got .*\.{cls_name}, "
                                        rf"a subclass of flexctl\._core\.{kind} "):
        export.cpp(_subclass_instance(row, cls_name), "axis1")


@pytest.mark.parametrize("cls_name", ["MyModel", *_KINDS])
def test_a_cnia_whose_model_is_a_subclass_is_refused_naming_controller(cls_name):
    """Second review: a Preisach subclass as a Cnia's model gave KeyError 'MyModel'; one named ImpulseShaper got
    the shaper's rules (AttributeError); one named Preisach was exported. Each is now a TypeError naming
    ``controller`` and its model."""
    sub = type(cls_name, (_core.Preisach,), {})
    cnia = _core.Cnia(sub(**CNIA_MODEL))
    with pytest.raises(TypeError, match=rf"^controller: its model must be a flexctl\._core class itself, got "
                                        rf".*\.{cls_name}, a subclass of flexctl\._core\.Preisach "):
        export.cpp(cnia, "axis1")
    assert "using Model = flexctl::Preisach<" in export.cpp(_core.Cnia(_core.Preisach(**CNIA_MODEL)), "axis1")
