"""Every public function of flexctl.identify, and ``python -m flexctl calibrate``, under hostile input.

One family of inputs per kind of parameter (a record, a sample period, a count, a file name), each value
substituted for one parameter of each function that takes such a parameter, the others left at a clean baseline.
Each call must either return a correct result (checked: finite, in range, and, for a scaled input, the baseline's
result scaled) or raise ValueError/TypeError whose message starts with the name of one of that function's
parameters; nothing else escapes (no scipy or numpy message, no other exception, no RuntimeWarning).
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import warnings

import numpy as np
import pytest

from flexctl import __main__ as cli
from flexctl import _testing, identify

DBL_MAX = float(np.finfo(np.float64).max)
TINY = float(np.finfo(np.float64).tiny)
DT = 1e-3
T = np.arange(1500) * DT
# two lightly damped modes on an offset that keeps the record away from zero; largest magnitude 1
RECORD = 3.0 + sum(a * np.exp(-z * w * T) * np.cos(w * math.sqrt(1 - z * z) * T + p)
                   for w, z, a, p in [(2 * math.pi * 7.0, 0.02, 1.0, 0.3), (2 * math.pi * 19.0, 0.01, 0.4, -1.0)])
RECORD = RECORD / np.max(np.abs(RECORD))
F = np.linspace(0.0, 50.0, 1001)
PSD = 1e-3 + sum(h * (2 * z) ** 2 / ((1 - (F / fn) ** 2) ** 2 + (2 * z * F / fn) ** 2)
                 for fn, z, h in [(7.0, 0.03, 5.0), (21.0, 0.015, 1.0)])


def _noise():
    return _testing.rng().standard_normal(1500)


def arrays(base: np.ndarray) -> dict:
    """Hostile values for an array parameter whose clean value is ``base`` (1-D, positive or not):
    ``name -> (value, factor)``, factor the scaling of ``base`` the value is (its result is the baseline's
    scaled), or None when only the result's sanity can be checked."""
    with np.errstate(over="ignore"):
        spike = np.zeros(base.size)
        spike[base.size // 3] = 1.0
        return {
            "empty": (np.zeros(0), None),
            "one sample": (base[:1], None),
            "too short": (base[: identify.MIN_SAMPLES - 1], None),
            "2-D": (base[: base.size // 2 * 2].reshape(-1, 2), None),
            "column": (base[:, None], None),
            "scalar": (1.5, None),
            "a Python int beyond float64": (10**400, None),
            "nan": (np.where(np.arange(base.size) == 7, np.nan, base), None),
            "inf": (np.where(np.arange(base.size) == 0, np.inf, base), None),
            "-inf": (np.where(np.arange(base.size) == base.size - 1, -np.inf, base), None),
            "overflowed product": (base * DBL_MAX * 4.0, None),
            "zeros": (np.zeros(base.size), None),
            "constant DBL_MAX": (np.full(base.size, DBL_MAX), None),
            "alternating DBL_MAX": (DBL_MAX * (-1.0) ** np.arange(base.size), None),
            "one sample DBL_MAX, the rest subnormal": (np.where(spike > 0, DBL_MAX, 5e-324 * np.sign(base)), None),
            "spike": (spike, None),
            "white noise": (_noise(), None),
            "ramp": (np.arange(base.size) * 1e-3, None),
            "smallest subnormals": (np.ldexp(np.round(base * 8.0), -1074), None),
            "subnormal scale": (base * 1e-310, None),
            "tiny scale": (base * 1e-300, 1e-300),
            "huge scale": (base * 1e300, 1e300),
            "DBL_MAX scale": (base * (DBL_MAX / np.max(np.abs(base))), DBL_MAX / np.max(np.abs(base))),
            "negated": (-base, None),
            "float32": (base.astype(np.float32), None),
            "a list": (base.tolist(), 1.0),
            "integers": ((base * 1000).astype(np.int64), None),
            "strings": (["1.0"] * base.size, None),
            "None": (None, None),
            "bools": (np.ones(base.size, dtype=bool), None),
            "complex": (base.astype(complex), None),
            "objects": (np.array(list(base), dtype=object), None),
            "ragged": ([[1.0, 2.0], [3.0]], None),
            "a dict": ({}, None),
        }


SCALARS = {
    "zero": 0.0, "negative": -1e-3, "nan": math.nan, "inf": math.inf, "-inf": -math.inf,
    "smallest subnormal": 5e-324, "subnormal": 1e-310, "DT_MIN": identify.DT_MIN, "below DT_MIN": 1.7e-308,
    "tiny": 1e-300, "huge": 1e300, "DBL_MAX": DBL_MAX, "a string": "1e-3", "None": None, "True": True,
    "a Python int beyond float64": 10**400, "an array": np.array([1e-3]), "complex": 1e-3 + 0j,
    "float32": np.float32(1e-3), "numpy int": np.int64(1),
}
COUNTS = {
    "zero": 0, "negative": -1, "one": 1, "huge": 10**30, "a float": 1.5, "a whole float": 2.0, "a string": "2",
    "True": True, "numpy int": np.int64(2), "nan": math.nan,
}


def expect_named(exc: BaseException, params) -> None:
    assert isinstance(exc, (ValueError, TypeError)), repr(exc)
    assert re.match(rf"^({'|'.join(params)}): ", str(exc)), f"{type(exc).__name__}: {exc}"


def call(fn, kwargs):
    """``fn(**kwargs)`` with every warning recorded: (result or exception, warnings)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = fn(**kwargs)
        except Exception as exc:  # noqa: BLE001 - the test asserts what escaped
            out = exc
    return out, [f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})" for w in caught]


def check_modes(found) -> None:
    assert isinstance(found, identify.Modes) and len(found) >= 1
    for m in found:
        assert isinstance(m, identify.Mode)
        assert math.isfinite(m.wn) and m.wn > 0.0
        assert 0.0 <= m.zeta <= identify.ZETA_MAX
        assert math.isfinite(m.amplitude) and m.amplitude >= 0.0 and math.isfinite(m.phase)
    assert math.isfinite(found.nrmse) and found.nrmse >= 0.0
    assert math.isfinite(found.noise_rms) and found.noise_rms >= 0.0
    assert np.all(np.isfinite(found.fitted))


# the baselines' results: a scaled input must give them scaled. The clean fit's tolerance (the noise-free tests of
# test_identify.py); the half-ulp rounding of a scaled sample is far below it.
REL = 1e-6


def same_as(found, base, wn_factor=1.0, amplitude_factor=1.0):
    assert len(found) == len(base)
    for m, b in zip(found, base):
        assert m.wn == pytest.approx(b.wn * wn_factor, rel=REL)
        assert m.zeta == pytest.approx(b.zeta, rel=REL)
        assert m.amplitude == pytest.approx(b.amplitude * amplitude_factor, rel=REL)


BASE_MODES = identify.modes(RECORD, DT)
PER_SAMPLE = identify.modes(RECORD, 1.0)
BASE_PSD = identify.psd(RECORD, DT)
BASE_FROM_PSD = identify.modes_from_psd(F, PSD)


def _cases():
    """(function name, parameter, case name, kwargs, check or None)."""
    out = []
    modes_base = {"y": RECORD, "dt": DT, "n_modes": None}
    psd_base = {"y": RECORD, "dt": DT, "nperseg": None}
    spec_base = {"f_hz": F, "psd": PSD, "n_modes": None}
    for case, (value, factor) in arrays(RECORD).items():
        out.append(("modes", "y", case, {**modes_base, "y": value},
                    None if factor is None else ("amplitude", factor)))
        out.append(("psd", "y", case, {**psd_base, "y": value}, None if factor is None else ("power", factor)))
    for case, value in SCALARS.items():
        out.append(("modes", "dt", case, {**modes_base, "dt": value}, ("period", value)))
        out.append(("psd", "dt", case, {**psd_base, "dt": value}, ("period", value)))
    for case, value in COUNTS.items():
        out.append(("modes", "n_modes", case, {**modes_base, "n_modes": value}, None))
        out.append(("modes_from_psd", "n_modes", case, {**spec_base, "n_modes": value}, None))
        out.append(("psd", "nperseg", case, {**psd_base, "nperseg": value}, None))
    for case, (value, factor) in arrays(F).items():
        out.append(("modes_from_psd", "f_hz", case, {**spec_base, "f_hz": value},
                    None if factor is None else ("frequency", factor)))
    for case, (value, factor) in arrays(PSD).items():
        out.append(("modes_from_psd", "psd", case, {**spec_base, "psd": value},
                    None if factor is None else ("amplitude", factor)))
    return out


PARAMS = {"modes": ("y", "dt", "n_modes"), "psd": ("y", "dt", "nperseg"),
          "modes_from_psd": ("f_hz", "psd", "n_modes"), "read_csv": ("path", "dt")}
CASES = _cases()


def test_the_family_covers_every_public_function():
    public = {n for n in identify.__all__ if callable(getattr(identify, n)) and not isinstance(
        getattr(identify, n), type)}
    assert public == set(PARAMS)
    assert {c[0] for c in CASES} | {"read_csv"} == public


def check_scaled(fn_name, kwargs, out, check) -> None:
    kind, factor = check
    if fn_name == "modes":
        if kind == "amplitude":
            same_as(out, BASE_MODES, amplitude_factor=factor)
        else:  # a period: frequencies per sample over dt (exactly: test_identify's dt tests)
            same_as(out, PER_SAMPLE, wn_factor=1.0 / float(factor))
    elif fn_name == "modes_from_psd":
        same_as(out, BASE_FROM_PSD, **({"wn_factor": factor} if kind == "frequency" else
                                      {"amplitude_factor": factor}))
    else:
        f, p = out
        assert np.all(np.isfinite(f)) and np.all(np.diff(f) > 0.0) and np.all(np.isfinite(p)) and np.all(p >= 0.0)
        if kind == "power":
            # Welch's estimate is quadratic: p(c y) = c**2 p(y), up to the rounding of the scaled samples, which an
            # FFT propagates to every bin as O(u log2 N) of the largest (Higham, "Accuracy and Stability of
            # Numerical Algorithms", 2002, thm. 24.2): relative to the peak, not to a small bin
            assert np.array_equal(f, BASE_PSD[0])
            base = BASE_PSD[1] * factor**2
            np.testing.assert_allclose(p, base, rtol=1e-12, atol=1e-13 * float(np.max(base)))
        else:
            # p(dt) dt0 / dt = p(dt0) up to the rounding of the fs scaling, propagated the same way
            dt = float(factor)
            np.testing.assert_allclose(f * dt, BASE_PSD[0] * DT, rtol=1e-13, atol=0.0)
            base = BASE_PSD[1] / DT
            np.testing.assert_allclose(p / dt, base, rtol=1e-12, atol=1e-13 * float(np.max(base)))


@pytest.mark.parametrize("fn_name, param, case, kwargs, check", CASES,
                         ids=[f"{c[0]}-{c[1]}-{c[2]}" for c in CASES])
def test_a_correct_result_or_a_named_refusal(fn_name, param, case, kwargs, check):
    out, caught = call(getattr(identify, fn_name), kwargs)
    assert caught == []
    if isinstance(out, BaseException):
        expect_named(out, PARAMS[fn_name])
        return
    if fn_name == "psd":
        f, p = out
        assert np.all(np.isfinite(f)) and np.all(np.diff(f) > 0.0) and np.all(np.isfinite(p)) and np.all(p >= 0.0)
        assert f.shape == p.shape and f[0] == 0.0
    else:
        check_modes(out)
    valid_scalar = check is not None and check[0] == "period" and isinstance(check[1], float) and \
        math.isfinite(check[1]) and check[1] > 0.0
    if check is not None and (check[0] != "period" or valid_scalar):
        check_scaled(fn_name, kwargs, out, check)


@pytest.mark.parametrize("case", ["scalar", "none", "int fd", "bytes", "pathlike", "empty", "directory",
                                  "missing", "nul", "list"])
def test_read_csv_path_family(tmp_path, case):
    good = tmp_path / "y.csv"
    np.savetxt(good, RECORD)
    value = {"scalar": 1.5, "none": None, "int fd": 0, "bytes": bytes(good), "pathlike": good, "empty": "",
             "directory": tmp_path, "missing": tmp_path / "no.csv", "nul": str(good) + "\0", "list": [str(good)]}[case]
    out, caught = call(identify.read_csv, {"path": value, "dt": DT})
    assert caught == []
    if isinstance(out, BaseException):
        expect_named(out, PARAMS["read_csv"])
        assert case not in ("bytes", "pathlike")
    else:
        y, dt = out
        assert np.array_equal(y, np.loadtxt(good)) and dt == DT


@pytest.mark.parametrize("case", SCALARS)
def test_read_csv_dt_family(tmp_path, case):
    one = tmp_path / "y.csv"
    np.savetxt(one, RECORD)
    two = tmp_path / "ty.csv"
    np.savetxt(two, np.column_stack((T, RECORD)), delimiter=",")
    for path in (one, two):
        out, caught = call(identify.read_csv, {"path": path, "dt": SCALARS[case]})
        assert caught == []
        if isinstance(out, BaseException):
            expect_named(out, PARAMS["read_csv"])
        elif SCALARS[case] is None:  # a two-column file's dt is its time column's
            assert path == two and out[1] == pytest.approx(DT, rel=1e-12)
            assert np.array_equal(out[0], np.loadtxt(two, delimiter=",")[:, 1])
        else:  # a one-column file takes dt as given, > 0 and finite
            assert path == one and out[1] == float(SCALARS[case]) and 0.0 < out[1] < math.inf
            assert np.array_equal(out[0], np.loadtxt(one))


# --- the calibrate command line: the same families through the file and --dt ----------------------------------

CLI_NAMES = ("path", "dt", "y", "psd", "f_hz", "band", "max_duration")


def run_cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        code = cli.main(["calibrate", *map(str, args)])
    return code, out.getvalue(), err.getvalue(), [str(w.message) for w in caught]


def check_cli(code, out, err, caught):
    assert caught == []
    if code == 0:
        assert err == "" and out.strip().splitlines()[-1].startswith("suggested shaper: ")
        return
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    prefix = "python -m flexctl: error: calibrate: "
    assert lines[0].startswith(prefix)
    assert re.match(rf"^({'|'.join(CLI_NAMES)}): ", lines[0][len(prefix):]), lines[0]


CLI_DT = ["5e-324", "1e-310", "1.7e-308", repr(identify.DT_MIN), "1e-300", "1e300", "nan", "inf", "-inf", "0",
          "-1e-3"]


CLI_DT_CASES = [(dt, psd) for dt in CLI_DT for psd in (False, True)] + [
    (repr(DBL_MAX), True), (repr(DBL_MAX), False)]


@pytest.mark.parametrize("dt, psd", CLI_DT_CASES)
def test_calibrate_cli_dt_family(tmp_path, dt, psd):
    path = tmp_path / "y.csv"
    np.savetxt(path, 1.0 - RECORD + RECORD[-1])
    check_cli(*run_cli(path, f"--dt={dt}", *(["--psd"] if psd else [])))


CLI_RECORDS = ["zeros", "constant DBL_MAX", "alternating DBL_MAX", "one sample DBL_MAX, the rest subnormal",
               "spike", "white noise", "ramp", "smallest subnormals", "subnormal scale", "tiny scale", "huge scale",
               "DBL_MAX scale", "too short", "nan", "inf"]


@pytest.mark.parametrize("psd", [False, True], ids=["modes", "psd"])
@pytest.mark.parametrize("case", CLI_RECORDS)
def test_calibrate_cli_record_family(tmp_path, case, psd):
    value = np.asarray(arrays(RECORD)[case][0], dtype=float)
    path = tmp_path / "y.csv"
    np.savetxt(path, value, fmt="%.17g")
    check_cli(*run_cli(path, f"--dt={DT}", *(["--psd"] if psd else [])))

