"""``python -m flexctl calibrate FILE.csv``: CSV reading, the suggestion, odd arguments; and the calibrate demo."""

from __future__ import annotations

import json
import math
import re
import sys

import numpy as np
import pytest

import _demo_cache
from flexctl import __main__ as cli
from flexctl import _testing, identify
from flexctl.papers.demos import calibrate as demo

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


@pytest.mark.slow  # matplotlib drawing and writing the figure
def test_plot_is_written(capsys, two_columns, tmp_path):
    png = tmp_path / "cal.png"
    code, out, err = run(capsys, two_columns, "--plot", png)
    assert code == 0, err
    assert out.strip().splitlines()[-1] == f"plot written to {png}"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


@pytest.mark.slow  # calibrate end to end on a 200 000-sample record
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

@pytest.mark.slow  # the demo run through the command line: 3-20 s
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


# --- CSV dialects (issue 20): what spreadsheets and loggers write, through read_csv and the command line ---------

SEPARATORS = {"comma": ",", "comma and blank": ", ", "semicolon": ";", "tab": "\t", "blanks": "   "}
EOLS = {"LF": "\n", "CRLF": "\r\n", "CR": "\r"}


def dialect(t, y, sep=",", quote=False, header=None, bom=False, eol="\n", trailing=0, comment=False, sep_line=False):
    """The text a writer of that dialect makes of the columns t (None: one column) and y (repr: exact)."""
    def field(x):
        return f'"{x}"' if quote else x

    cols = [y] if t is None else [t, y]
    lines = ["sep=" + sep.strip()] if sep_line else []
    if comment:
        lines.append("# exported by a logger")
    if header is not None:
        lines.append(sep.join(field(h) for h in header[-len(cols):]))
    lines += [sep.join(field(repr(float(c[i]))) for c in cols) for i in range(len(y))]
    return ("\ufeff" if bom else "") + eol.join(lines) + eol + eol * trailing


def write_text(tmp_path, text, name="d.csv"):
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return path


SHORT_T, SHORT_Y = T[:64], Y[:64]


@pytest.mark.parametrize("sep", SEPARATORS)
@pytest.mark.parametrize("quote", [False, True], ids=["bare", "quoted"])
@pytest.mark.parametrize("header", [None, ("t", "y"), ("time [s]", "accel [m/s^2]")], ids=["no header", "t,y",
                                                                                            "names with units"])
@pytest.mark.parametrize("columns", [1, 2])
def test_read_csv_reads_every_dialect(tmp_path, sep, quote, header, columns):
    if sep == "blanks" and header is not None and " " in header[0]:
        header = ("time_s", "accel")  # blank separated: a name cannot hold a blank
    t = None if columns == 1 else SHORT_T
    for bom in (False, True):
        for eol in EOLS.values():
            for trailing, comment, sep_line in ((0, False, False), (3, True, sep != "blanks")):
                case = dict(bom=bom, eol=eol, trailing=trailing, comment=comment, sep_line=sep_line)
                path = write_text(tmp_path, dialect(t, SHORT_Y, SEPARATORS[sep], quote, header, **case))
                y, dt = identify.read_csv(path, DT if columns == 1 else None)
                assert np.array_equal(y, SHORT_Y), case  # repr round-trips: the very samples
                # the time column's span over n - 1 (repr is exact: one subtraction's and one division's rounding)
                assert dt == (DT if columns == 1 else (SHORT_T[-1] - SHORT_T[0]) / (SHORT_T.size - 1)), case


@pytest.mark.parametrize("options", [
    dict(sep=",", quote=True, header=("t", "y"), bom=True, eol="\r\n", trailing=2),
    dict(sep=";", quote=False, header=None, bom=True, eol="\n"),
    dict(sep="\t", quote=True, header=("time", "y"), eol="\r"),
    dict(sep="   ", header=None, comment=True),
    dict(sep=";", quote=True, header=("t", "y"), sep_line=True, eol="\r\n"),
], ids=["quoted BOM CRLF", "semicolon BOM no header", "tab quoted CR", "blanks comment", "excel sep= line"])
def test_calibrate_reads_every_dialect(capsys, tmp_path, options):
    path = write_text(tmp_path, dialect(T, Y, **options))
    code, out, err = run(capsys, path, "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["dt"] == pytest.approx(DT, rel=1e-12)
    check_modes(result["modes"])


def test_calibrate_reads_a_quoted_one_column_file_with_a_bom(capsys, tmp_path):
    path = write_text(tmp_path, dialect(None, Y, quote=True, bom=True, eol="\r\n"))
    code, out, err = run(capsys, path, "--dt", DT, "--json")
    assert code == 0, err
    check_modes(json.loads(out)["modes"])


def test_the_issue_s_files_are_read(tmp_path):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf0,1\n0.5,2\n1.0,3\n")  # was: line 1: not a number
    y, dt = identify.read_csv(bom)
    assert y.tolist() == [1.0, 2.0, 3.0] and dt == 0.5
    quoted = tmp_path / "quoted.csv"
    quoted.write_text('"0","1"\n"0.5","2"\n"1.0","3"\n')  # was: no samples in the file
    y, dt = identify.read_csv(quoted)
    assert y.tolist() == [1.0, 2.0, 3.0] and dt == 0.5


# decimal commas as the writers of such locales write them: each refused, saying so, at the first sample's line
DECIMAL_COMMA = {
    "semicolon": dict(sep=";"),
    "tab": dict(sep="\t"),
    "blanks": dict(sep=" "),
    "quoted, comma separated": dict(sep=",", quote=True),
    "quoted, semicolon separated": dict(sep=";", quote=True),
}


def comma_text(options, header, bom, eol, columns=2):
    text = dialect(None if columns == 1 else SHORT_T + 1.0, SHORT_Y + 2.0, header=header, bom=bom, eol=eol,
                   **options)
    return text.replace(".", ",")


# one column has no separator: only a quoted one shows its comma for what it is (a bare "2,5" is also the pair
# (2, 5): test_comma_separated_... below)
WRITERS = [(w, 2) for w in DECIMAL_COMMA] + [(w, 1) for w in DECIMAL_COMMA if DECIMAL_COMMA[w].get("quote")]


@pytest.mark.parametrize("writer, columns", WRITERS, ids=[f"{w}-{c} column(s)" for w, c in WRITERS])
@pytest.mark.parametrize("header", [None, ("t", "y")], ids=["no header", "header"])
@pytest.mark.parametrize("bom, eol", [(False, "\n"), (True, "\r\n")], ids=["LF", "BOM CRLF"])
def test_decimal_commas_are_refused_saying_so(capsys, tmp_path, writer, header, bom, eol, columns):
    path = write_text(tmp_path, comma_text(DECIMAL_COMMA[writer], header, bom, eol, columns))
    line = 1 if header is None else 2
    message = rf"^path: {re.escape(str(path))}: line {line}: '[0-9,]+' has a decimal comma; write the numbers " \
              r"with a decimal point"
    with pytest.raises(ValueError, match=message):
        identify.read_csv(path, DT if columns == 1 else None)
    code, out, err = run(capsys, path, *(["--dt", DT] if columns == 1 else []))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert re.search(message[1:], err) and "decimal comma" in err


@pytest.mark.parametrize("text", ["0,001\n0,002\n0,003\n", "t,y\n1,05\n2,05\n"])
def test_comma_separated_decimal_commas_with_a_leading_zero_are_refused(tmp_path, text):
    # "0,001" is no pair of integers a program writes: a decimal comma
    with pytest.raises(ValueError, match=r"^path: .*: line [12]: '[0-9,]+' has a decimal comma"):
        identify.read_csv(write_text(tmp_path, text), DT)


def test_comma_separated_integers_that_fail_say_a_decimal_comma_may_be_why(tmp_path):
    # "1,5" is as much the pair (1, 5) as one and a half: when such a file fails, the message says what it may be
    with pytest.raises(ValueError, match=r"the time column must ascend uniformly .* if the file writes decimal "
                                         r"commas, as in 1,5, write decimal points"):
        identify.read_csv(write_text(tmp_path, "1,5\n2,5\n4,5\n"))
    assert identify.read_csv(write_text(tmp_path, "0,512\n1,498\n2,530\n")) == (
        pytest.approx([512.0, 498.0, 530.0]), 1.0)  # ADC counts by sample: integers, read as two columns


@pytest.mark.parametrize("text, line", [
    ("t,y\nunits,m\n0,1\n", 2),            # a second header line
    ("0,1\nt,y\n0.5,2\n", 2),              # a header after the samples
    ("# c\n\nt,y\n# c\nu,v\n0,1\n", 5),    # comments and blank lines do not make a second header a first
    ("0,abc\n0.5,2\n", 1),                 # a first line with a number is no header
])
def test_exactly_one_header_line_is_skipped(tmp_path, text, line):
    with pytest.raises(ValueError, match=rf"^path: .*: line {line}: not a number in "):
        identify.read_csv(write_text(tmp_path, text))


def test_blank_trailing_lines_and_comments_are_not_samples(tmp_path):
    y, dt = identify.read_csv(write_text(tmp_path, "t,y\r\n0,1\r\n0.5,2 # late\r\n1.0,3\r\n\r\n  \r\n\t\r\n"))
    assert y.tolist() == [1.0, 2.0, 3.0] and dt == 0.5


def test_a_utf16_file_is_refused_as_not_utf8(tmp_path):
    path = tmp_path / "u16.csv"
    path.write_bytes("t,y\n0,1\n".encode("utf-16"))
    with pytest.raises(ValueError, match=r"^path: .*: cannot be read \(not UTF-8 text"):
        identify.read_csv(path)


def test_commas_with_blanks_and_trailing_commas_are_separators(tmp_path):
    # "0, 5," is no decimal comma: integers separated by a comma and a blank, a trailing comma
    y, dt = identify.read_csv(write_text(tmp_path, "0, 5,\n1, 6,\n2, 7,\n"))
    assert y.tolist() == [5.0, 6.0, 7.0] and dt == 1.0


# --- empty fields (issue 20): a column left blank is refused naming its line and column, in every dialect --------

FIELD_SEPARATORS = {k: v for k, v in SEPARATORS.items() if k != "blanks"}


@pytest.mark.parametrize("sep", FIELD_SEPARATORS)
@pytest.mark.parametrize("quote", [False, True], ids=["bare", "quoted"])
@pytest.mark.parametrize("header", [None, ("t", "x", "y")], ids=["no header", "t,x,y"])
@pytest.mark.parametrize("empty", [0, 1, 2], ids=["first column", "middle column", "last column"])
def test_an_empty_field_is_refused_naming_its_line_and_column(capsys, tmp_path, sep, quote, header, empty):
    """A ``t, x, y`` export whose ``x`` (or ``t``, or ``y`` before a last separator) was left blank is three
    columns of which one is empty: never read as the two others. Each row writes the empty field bare or as
    ``""``."""
    s = SEPARATORS[sep]
    cols = [SHORT_T, SHORT_Y, SHORT_Y]
    lines = [] if header is None else [s.join(header)]
    for i in range(len(SHORT_Y)):
        fields = [f'"{float(c[i])!r}"' if quote else repr(float(c[i])) for c in cols]
        fields[empty] = '""' if quote and i % 2 else ""
        lines.append(s.join(fields) + (s if empty == 2 else ""))  # an empty last field: then a separator ends it
    path = write_text(tmp_path, "\n".join(lines) + "\n")
    line = 1 if header is None else 2
    message = rf"^path: {re.escape(str(path))}: line {line}, column {empty + 1}: empty field in "
    with pytest.raises(ValueError, match=message):
        identify.read_csv(path)
    code, out, err = run(capsys, path)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and re.search(message[1:], err), err


@pytest.mark.parametrize("text", ["0.0   1.0\n0.5  2.0\n1.0 3.0\n", "  0.0  1.0  \n0.5 \u00a0    2.0\n 1.0 3.0\n"])
def test_a_blank_separated_file_counts_a_run_of_blanks_as_one_separator(tmp_path, text):
    y, dt = identify.read_csv(write_text(tmp_path, text))
    assert y.tolist() == [1.0, 2.0, 3.0] and dt == 0.5


# --- what is not a regular file, or not a record, is refused without reading it whole (issue 20) -------------------

def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    import os
    import threading

    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    got = {}
    worker = threading.Thread(target=lambda: got.setdefault("out", _refusal(identify.read_csv, fifo)), daemon=True)
    worker.start()
    worker.join(30.0)
    if worker.is_alive():  # unblock the reader (it waits for a writer), then fail
        with open(fifo, "w"):
            pass
        worker.join(30.0)
        pytest.fail("read_csv blocked on a FIFO")
    assert re.match(rf"^path: {re.escape(str(fifo))}: not a regular file \(a FIFO\)", got["out"]), got


def _refusal(f, *args):
    try:
        f(*args)
    except ValueError as exc:
        return str(exc)
    return "no refusal"


@pytest.mark.parametrize("path, kind", [("/dev/zero", "a character device"), ("/dev/urandom", "a character device"),
                                        ("/dev/null", "a character device"), (".", "a directory")])
def test_devices_and_directories_are_not_regular_files(path, kind):
    """/dev/zero and /dev/urandom never end: read whole, they grow until memory runs out."""
    with pytest.raises(ValueError, match=rf"^path: {re.escape(path)}: not a regular file \({kind}\)"):
        identify.read_csv(path, DT)


@pytest.mark.parametrize("content, why", [
    (b"\0" * (identify.MAX_LINE * 3), r"line 1: longer than \d+ characters"),
    (b"0,1\n" + b"7" * (identify.MAX_LINE * 3), r"line 2: longer than \d+ characters"),
    (b"0,1\n0.5,2\n" + bytes(range(128, 256)) * (identify.MAX_LINE // 32),
     r"line 3: cannot be read \(not UTF-8 text: byte 0x80 at byte offset 10 of the file\)"),
], ids=["NULs", "digits", "binary"])
def test_a_file_that_is_no_record_is_refused_at_its_first_bad_line(tmp_path, monkeypatch, content, why):
    """Read line by line: what follows the first bad line is never read (each line read is counted)."""
    import builtins

    path = tmp_path / "big.csv"
    path.write_bytes(content)
    read = []

    class Counted:
        def __init__(self, fh):
            self.fh = fh

        def readline(self, *args):
            read.append(None)
            out = self.fh.readline(*args)
            read[-1] = len(out)
            return out

        def fileno(self):
            return self.fh.fileno()

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

    monkeypatch.setattr(identify, "open", lambda *a, **k: Counted(builtins.open(*a, **k)), raising=False)
    with pytest.raises(ValueError, match=rf"^path: {re.escape(str(path))}: {why}"):
        identify.read_csv(path)
    assert 1 <= len(read) <= 3 and sum(r or 0 for r in read) <= len(content) // 2, (read, len(content))


# --- numbers printed in general formats (issue 20): a record's time may be in any unit ---------------------------

@pytest.mark.parametrize("scale", [1e-300, 2.0**-600, 1e-3, 1.0, 2.0**600, 1e300])
def test_calibrate_prints_every_number_in_a_general_format(capsys, tmp_path, scale):
    """Time in units of ``scale`` s: the frequencies scale by ``1 / scale`` and the delays by ``scale``, and each
    prints as the JSON value to the format's precision (%.6g: half a unit in the 6th digit, 5e-6 relative; %.4g
    for zeta; %.5g for the table's delays), in lines of ordinary length (no 300-digit or 0.0000 Hz fields)."""
    path = write_text(tmp_path, dialect(T * scale, Y))
    code, out, err = run(capsys, path, "--json")
    assert code == 0, err
    result = json.loads(out)
    code, out, err = run(capsys, path)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert max(map(len, lines)) < 100, lines
    modes = result["modes"]
    for m, line in zip(modes, lines[1:1 + len(modes)]):
        words = line.split()
        assert words[1] == "Hz" and words[2] == "zeta", line
        assert float(words[0]) == pytest.approx(m["f_hz"], rel=5e-6, abs=0.0), line
        assert float(words[3]) == pytest.approx(m["zeta"], rel=5e-4, abs=0.0), line
    table = lines[1 + len(modes) + 1:-1]
    assert len(table) == len(result["ranking"])
    for r, line in zip(result["ranking"], table):
        assert line.split()[0] == r["name"]
        assert float(line.split()[-1]) == pytest.approx(r["duration"], rel=5e-5, abs=0.0), line


@pytest.mark.parametrize("scale", [1e-300, 1.0, 1e300])
def test_the_demo_report_prints_every_number_in_a_general_format(scale):
    """demo.report of metrics in other units (frequencies times 1 / scale, delays times scale; a zeta of 1e-43 as
    identify clamps a growing record's; a p2p of 1e-200): every number reads back to its format's precision."""
    f = 4.0 / scale
    metrics = {"true_modes": [{"f_hz": f}], "modes": [{"f_hz": f * (1 + 2.5e-5), "zeta": 1e-43}],
               "frequency_errors": [2.5e-5], "fit_nrmse": 0.08, "band": 0.1, "true_band_residual": 0.04,
               "ranking": [{"name": "zv", "residual": 0.15, "duration": 0.125 * scale}], "suggested": "zv",
               "simulated": [{"ratio": 0.9, "shaped": 1e-200, "unshaped": 1.9}]}
    lines = demo.report(metrics).splitlines()
    assert max(map(len, lines)) < 100, lines
    true_f, _, got_f, _, zeta, err, _ = lines[1].split()
    assert float(true_f) == pytest.approx(f, rel=5e-4, abs=0.0)  # %.4g
    assert float(got_f) == pytest.approx(f * (1 + 2.5e-5), rel=5e-6, abs=0.0)  # %.6g
    assert float(zeta.removeprefix("z=")) == pytest.approx(1e-43, rel=5e-4, abs=0.0)
    assert float(err) == pytest.approx(2.5e-3, rel=5e-3, abs=0.0)  # %.3g of the error in %
    assert float(lines[3].split()[-2]) == pytest.approx(0.125 * scale, rel=5e-6, abs=0.0)
    words = lines[-1].replace("(", " ").replace(")", " ").split()
    assert float(words[words.index("p2p") + 1]) == pytest.approx(1e-200, rel=5e-4, abs=0.0)


# --- second review: line numbers and byte offsets of a bad byte, the MAX_LINE bound, messages of bounded length ----

@pytest.mark.parametrize("before, newline", [(0, "\n"), (1, "\n"), (401, "\r\n"), (401, "\r"), (3000, "\n"),
                                             (20000, "\r\n")])
@pytest.mark.parametrize("bom", [b"", b"\xef\xbb\xbf"])
def test_a_byte_that_is_not_utf8_is_reported_by_line_and_file_offset(tmp_path, before, newline, bom):
    """Second review: a Latin-1 byte late in a file was reported at a position inside the reader's buffer (2749
    for file offset 10941, line 402) with no line number. Now its line and its byte offset in the file are given,
    for any line end (a CRLF split by the 64 KiB block boundary of the scan included) and with a byte-order mark."""
    head = bom + "".join(f"{i * 1e-3!r},{math.sin(i)!r}{newline}" for i in range(before)).encode()
    bad = "0.5,1.0 # caf".encode() + b"\xe9"
    path = tmp_path / "latin1.csv"
    path.write_bytes(head + bad + newline.encode() + b"1.0,2.0" + newline.encode())
    with pytest.raises(ValueError) as info:
        identify.read_csv(path)
    assert str(info.value) == (f"path: {path}: line {before + 1}: cannot be read (not UTF-8 text: byte 0xe9 at byte "
                               f"offset {len(head) + len(bad) - 1} of the file); save it as UTF-8")


@pytest.mark.parametrize("end", ["", "\n", "\r\n", "\r"])
def test_a_line_of_exactly_max_line_characters_is_read(tmp_path, end):
    """Second review: a last line of exactly MAX_LINE characters (no newline) was refused as longer than MAX_LINE;
    one of MAX_LINE characters is read (a one-column file: one number padded with blanks), MAX_LINE + 1 is not."""
    line = "2.5".ljust(identify.MAX_LINE)
    y, dt = identify.read_csv(write_text(tmp_path, "1.5\n" + line + end), dt=0.1)
    assert y.tolist() == [1.5, 2.5] and dt == 0.1
    with pytest.raises(ValueError, match=rf"^path: .*: line 2: longer than {identify.MAX_LINE} characters"):
        identify.read_csv(write_text(tmp_path, "1.5\n" + line + " " + end), dt=0.1)


@pytest.mark.parametrize("line, why, bad", [
    ("0.5," + "1" * 400 + "e999", r"line 2: must be finite, got ", None),
    ("0.5,x" + "7" * 1000, r"line 2: not a number in ", None),
    ("0.5,," + "7" * 1000, r"line 2, column 2: empty field in ", None),
    ('"0,' + "5" * 1000 + '";1', r"line 2: '0,5+'\.\.\. has a decimal comma", "0," + "5" * 1000),
], ids=["finite", "number", "empty", "decimal comma"])
def test_a_message_shows_at_most_the_first_characters_of_a_bad_line(tmp_path, line, why, bad):
    """Second review: a 1 MB bad line was repeated whole in the message. At most identify.SHOWN characters of it
    (or of the bad field), as a repr and then "...", are shown."""
    path = write_text(tmp_path, "0,1\n" + line + "\n")
    with pytest.raises(ValueError, match=rf"^path: .*: {why}") as info:
        identify.read_csv(path)
    msg = str(info.value)
    assert repr((line if bad is None else bad)[:identify.SHOWN]) + "..." in msg, msg
    assert len(msg) <= len(str(path)) + identify.SHOWN + 140, msg
