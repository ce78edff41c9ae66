"""Command line: ``python -m flexctl demo NAME [--json] [--plot FILE]``, ``demo --list [--json]`` and
``calibrate FILE.csv [--dt DT] [--psd] [--band B] [--max-duration S] [--json] [--plot FILE]``.

The demos are the paper reproductions (:mod:`flexctl.papers.demos`), imported only when a ``demo`` command
runs; the library never imports them. Errors are one line on stderr with exit status 2. ``--plot`` is checked
before the demo runs: matplotlib must be installed, the file's directory must exist, and its extension must be
one matplotlib writes (a name without an extension gets matplotlib's default format, ``.png``, appended; the
message says so).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from . import __version__

PROG = "python -m flexctl"


class _UsageError(Exception):
    pass


def _fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def _plot_target(path: str) -> Path:
    """The file ``--plot path`` will write, or _UsageError (one line) if it cannot be written."""
    if not path.strip():
        raise _UsageError("--plot: expected a file name, got an empty string")
    from . import plot

    try:
        matplotlib = plot.matplotlib()
    except ImportError:
        raise _UsageError(f"--plot needs matplotlib: {plot.INSTALL_HINT}") from None
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    supported = FigureCanvasAgg(Figure()).get_supported_filetypes()
    target = Path(path)
    if target.is_dir():
        raise _UsageError(f"--plot: {path!r} is a directory, expected a file name")
    ext = target.suffix[1:].lower()
    if not ext:
        # matplotlib appends its default format; name the file it will actually write
        ext = str(matplotlib.rcParams["savefig.format"]).lower()
        target = target.with_name(target.name + "." + ext)
    if ext not in supported:
        raise _UsageError(f"--plot: unsupported file type {'.' + ext!r} for {path!r}; "
                          f"supported: {', '.join('.' + e for e in sorted(supported))}")
    if target.is_dir():
        raise _UsageError(f"--plot: {str(target)!r} is a directory, expected a file name")
    parent = target.parent
    if not parent.is_dir():
        raise _UsageError(f"--plot: the directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise _UsageError(f"--plot: the directory {str(parent)!r} is not writable")
    return target


CALIBRATE_HELP = """Identify the lightly damped modes in a recorded response and rank the shapers for them.

FILE.csv holds the samples: two columns t,y (time in s, uniformly sampled, then y) or one column y with --dt.
Separators: comma, semicolon, tab or blanks; one header line of names and lines starting with # are skipped.
By default y is a free decay or step response (flexctl.identify.modes); with --psd it is a broadband or
sweep excitation whose Welch spectrum is searched for resonances (flexctl.identify.modes_from_psd). The ranked
table (flexctl.shaping.recommend) lists each shaper's worst residual vibration over +/- --band around every
mode and its delay; the last line is the suggested shaper."""


def _calibrate(args) -> int:
    from . import identify, recommend

    target = None
    if args.plot is not None:
        try:
            target = _plot_target(args.plot)
        except _UsageError as exc:
            return _fail(str(exc))
    try:
        y, dt = identify.read_csv(args.file, args.dt)
        if args.psd:
            spectrum = identify.psd(y, dt)
            found = identify.modes_from_psd(*spectrum)
            ranking = recommend.recommend(spectrum, dt, band=args.band, max_duration=args.max_duration)
        else:
            spectrum = None
            found = identify.modes(y, dt)
            ranking = recommend.recommend(found, dt, band=args.band, max_duration=args.max_duration)
    except (ValueError, TypeError) as exc:
        return _fail(f"calibrate: {exc}")
    if target is not None:
        recommend.plot(ranking, str(target), y=y, dt=dt, spectrum=spectrum)
    if args.json:
        print(json.dumps({
            "dt": dt,
            "fit_nrmse": found.nrmse,
            "modes": [{"f_hz": m.f_hz, "wn": m.wn, "zeta": m.zeta, "amplitude": m.amplitude} for m in found],
            "ranking": [{"name": r.name, "residual": r.residual, "duration": r.duration,
                         "amplitudes": r.shaper.amplitudes.tolist(), "times": r.shaper.times.tolist()}
                        for r in ranking],
            "suggested": ranking.best.name,
        }))
        return 0
    print(f"{len(found)} mode(s), fit nrmse {found.nrmse:.3g}:")
    for m in found:
        # general formats: a record's time may be in any unit (1e-300 s gives a frequency of 1e300 Hz)
        print(f"  {m.f_hz:10.6g} Hz  zeta {m.zeta:.4g}  amplitude {m.amplitude:.4g}")
    print(ranking.table())
    if target is not None:
        print(f"plot written to {target}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description="flexctl demos")
    parser.add_argument("--version", action="version", version=f"flexctl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="run a demo")
    d.add_argument("name", nargs="?", help="demo name (see --list)")
    d.add_argument("--list", action="store_true", help="list the demos (with --json: a name -> summary object)")
    d.add_argument("--json", action="store_true", help="print the metrics as one JSON object, nothing else")
    d.add_argument("--plot", metavar="FILE", help="save a plot, e.g. FILE.png or FILE.pdf (needs flexctl[plot])")
    c = sub.add_parser("calibrate", help="identify the modes in a recorded response and suggest a shaper",
                       description=CALIBRATE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("file", metavar="FILE.csv", help="two columns t,y (s, uniform) or one column y with --dt")
    c.add_argument("--dt", type=float, help="sample period in s, for a one-column file")
    c.add_argument("--psd", action="store_true",
                   help="the record is a broadband/sweep excitation: find the modes in its Welch spectrum")
    c.add_argument("--band", type=float, default=0.1, help="relative frequency uncertainty (default 0.1: +/-10 %%)")
    c.add_argument("--max-duration", type=float, help="longest shaper delay allowed, s")
    c.add_argument("--json", action="store_true", help="print the modes and the ranking as one JSON object")
    c.add_argument("--plot", metavar="FILE", help="save the spectrum and residual curves (needs flexctl[plot])")
    args = parser.parse_args(argv)

    if args.command == "calibrate":
        return _calibrate(args)
    from .papers import demos  # the reproductions, reached only from the command line

    if args.list:
        summaries = {name: demos.summary(name) for name in demos.names()}
        width = max(map(len, summaries))
        if args.json:
            print(json.dumps(summaries))
        else:
            for name, summary in summaries.items():
                print(f"{name:{width}s} {summary}")
        return 0
    if not args.name:
        return _fail("demo: a demo name or --list is required")
    try:
        demos.check(args.name)
    except ValueError as exc:
        return _fail(str(exc))
    target = None
    if args.plot is not None:  # checked before the demo is imported (it loads scipy): a bad target fails at once
        try:
            target = _plot_target(args.plot)
        except _UsageError as exc:
            return _fail(str(exc))
    mod = demos.load(args.name)
    metrics = mod.run()
    if target is not None:
        mod.plot(metrics, str(target))
    if args.json:
        print(json.dumps(metrics))
    else:
        print(mod.report(metrics))
        if target is not None:
            print(f"plot written to {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
