"""``python -m flexctl calibrate FILE.csv``: CSV reading, the suggestion, odd arguments; and the calibrate demo."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

import _demo_cache
from flexctl import __main__ as cli
from flexctl import _testing, identify
from flexctl.demos import calibrate as demo

DT = 1e-3
T = np.arange(3000) * DT
TRUE = [(5.0, 0.02, 0.7), (13.0, 0.01, 0.3)]


def step(t):
    y = np.ones_like(t)
    for f, z, c in TRUE:
        wn = 2 * math.pi * f
        y -= c * np.exp(-z * wn * t) * np.cos(wn * math.sqrt(1 - z * z) * t)
    return y


Y = step(T) + 0.01 * _testing.rng().standard_normal(T.size)


def run(capsys, *args):
    code = cli.main(["calibrate", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def two_columns(tmp_path):
    path = tmp_path / "axis.csv"
    np.savetxt(path, np.column_stack((T, Y)), delimiter=",", header="t,y", comments="")
    return path


def check_modes(modes):
    got = sorted(m["f_hz"] for m in modes)
    assert len(got) == 2
    for g, (f, _, _) in zip(got, TRUE):
        assert abs(g - f) / f < 5e-3


def test_help_names_the_columns(capsys):
    with pytest.raises(SystemExit) as ex:
        cli.main(["calibrate", "--help"])
    assert ex.value.code == 0
    text = capsys.readouterr().out
    assert "t,y" in text and "--dt" in text and "one column" in text


def test_two_column_file_json(capsys, two_columns):
    code, out, err = run(capsys, two_columns, "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["dt"] == pytest.approx(DT, rel=1e-12)
    check_modes(result["modes"])
    assert result["suggested"] == result["ranking"][0]["name"]
    assert result["ranking"][0]["residual"] <= 0.05


def test_one_column_file_with_dt_prints_the_table(capsys, tmp_path):
    path = tmp_path / "y.txt"
    np.savetxt(path, Y)
    code, out, err = run(capsys, path, "--dt", DT, "--band", 0.05)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0].startswith("2 mode(s)")
    assert lines[-1].startswith("suggested shaper: ") and "+/-5 %" in lines[-1]


def test_plot_is_written(capsys, two_columns, tmp_path):
    png = tmp_path / "cal.png"
    code, out, err = run(capsys, two_columns, "--plot", png)
    assert code == 0, err
    assert out.strip().splitlines()[-1] == f"plot written to {png}"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_psd_mode_reads_a_broadband_record(capsys, tmp_path):
    from scipy import signal

    gen = _testing.rng(_testing.SEED + 1)
    u = gen.standard_normal(200_000)
    y = 0.01 * gen.standard_normal(u.size)
    for f, z, _ in TRUE:
        wn = 2 * math.pi * f
        num, den, _ = signal.cont2discrete(([wn * wn], [1, 2 * z * wn, wn * wn]), DT, method="zoh")
        y += signal.lfilter(num.ravel(), den, u)
    path = tmp_path / "sweep.csv"
    np.savetxt(path, y)
    code, out, err = run(capsys, path, "--dt", DT, "--psd", "--json")
    assert code == 0, err
    check_modes(json.loads(out)["modes"])


def write(tmp_path, text, name="bad.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("content, extra, why", [
    (None, (), "no such file"),
    ("t,y\n0,1\n0.001,abc\n", (), "line 3: not a number in '0.001,abc'"),
    ("t,y\n0,1\n0.001,nan\n", (), "line 3: must be finite"),
    ("0,1\n0.001,inf\n", (), "line 2: must be finite"),
    ("0,1\n0.001\n", (), "line 2: 1 columns, the first row has 2"),
    ("0,1,2\n1,2,3\n", (), "expected 1 column (y, with --dt) or 2 columns (t, y), got 3"),
    ("0,1\n0.001,2\n0.003,3\n0.004,1\n", (), "the time column must ascend uniformly"),
    ("1\n2\n3\n", (), "dt: a one-column file"),
    ("0,1\n0.001,2\n", ("--dt", "1e-3"), "dt: "),
    ("# only a comment\n", (), "no samples in the file"),
    ("1\n2\n3\n", ("--dt", "1e-3"), "y: too short, 3 samples"),
    ("\n".join(["2.5"] * 100), ("--dt", "1e-3"), "y: is constant"),
    ("\n".join(["1"] * 100), ("--dt", "-1"), "dt: must be > 0"),
    ("\n".join(["1"] * 100), ("--dt", "nan"), "dt: must be finite"),
])
def test_bad_input_is_one_line_and_status_2(capsys, tmp_path, content, extra, why):
    path = tmp_path / "missing.csv" if content is None else write(tmp_path, content)
    code, out, err = run(capsys, path, *extra)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m flexctl: error: calibrate: ") and why in lines[0], err


def test_binary_file_is_refused(capsys, tmp_path):
    path = tmp_path / "b.csv"
    path.write_bytes(b"\xff\xfe\x00\x01" * 10)
    code, _, err = run(capsys, path)
    assert code == 2 and "cannot be read" in err and len(err.strip().splitlines()) == 1


def test_plot_without_matplotlib_names_the_extra(capsys, two_columns, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    code, out, err = run(capsys, two_columns, "--plot", tmp_path / "x.png")
    assert code == 2 and out == ""
    assert err.strip() == "python -m flexctl: error: --plot needs matplotlib: pip install 'flexctl[plot]'"
    assert list(tmp_path.iterdir()) == [two_columns]


@pytest.mark.parametrize("args, why", [
    (["calibrate"], "the following arguments are required: FILE.csv"),
    (["calibrate", "x.csv", "--dt", "fast"], "argument --dt: invalid float value: 'fast'"),
    (["calibrate", "x.csv", "--band"], "argument --band: expected one argument"),
    (["calibrate", "x.csv", "--frobnicate"], "unrecognized arguments: --frobnicate"),
])
def test_odd_arguments_are_usage_errors(capsys, args, why):
    with pytest.raises(SystemExit) as ex:
        cli.main(args)
    assert ex.value.code == 2
    assert why in capsys.readouterr().err


def test_bad_band_is_refused(capsys, two_columns):
    code, _, err = run(capsys, two_columns, "--band", "0.7")
    assert code == 2 and "band: must lie in [0, 0.5)" in err


def test_read_csv_semicolons_header_and_comments(tmp_path):
    path = write(tmp_path, "# recorded on axis X\ntime;accel\n0;1.5\n0.5;2.5  # a comment\n1.0;3.5\n")
    y, dt = identify.read_csv(path)
    assert dt == 0.5 and y.tolist() == [1.5, 2.5, 3.5]


# --- the demo (run once per session through the command line, shared with test_demos) ------------------

def test_calibrate_demo_closes_the_loop():
    m = _demo_cache.metrics("calibrate")
    assert len(m["modes"]) == 2
    assert max(m["frequency_errors"]) < 0.02  # identified within 2 %
    assert m["true_band_residual"] <= 0.05  # the suggestion, on the true machine over +/-10 %
    assert m["suggested"] == m["ranking"][0]["name"]
    for s in m["simulated"]:
        assert s["unshaped"] == pytest.approx(2 * sum(c for _, _, c in demo.TRUE_MODES), rel=0.05)
        assert s["shaped"] <= 0.05 * s["unshaped"]


def test_max_duration_limits_the_table(capsys, two_columns):
    code, out, err = run(capsys, two_columns, "--json", "--max-duration", 0.25)
    assert code == 0, err
    assert all(r["duration"] <= 0.25 for r in json.loads(out)["ranking"])
    code, out, err = run(capsys, two_columns, "--max-duration", 0.01)
    assert code == 2 and "max_duration: no design is as short as 0.01 s" in err
