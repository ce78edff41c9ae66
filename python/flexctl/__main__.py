"""Command line: ``python -m flexctl demo NAME [--json] [--plot FILE.png]`` and ``demo --list``."""

from __future__ import annotations

import argparse
import json
import sys

from . import __version__, demos


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flexctl", description="flexctl demos")
    parser.add_argument("--version", action="version", version=f"flexctl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="run a demo")
    d.add_argument("name", nargs="?", help="demo name (see --list)")
    d.add_argument("--list", action="store_true", help="list the demos")
    d.add_argument("--json", action="store_true", help="print the metrics as one JSON object, nothing else")
    d.add_argument("--plot", metavar="FILE.png", help="save a plot (needs flexctl[plot])")
    args = parser.parse_args(argv)

    if args.list:
        for name in demos.names():
            print(f"{name:12s} {demos.load(name).SUMMARY}")
        return 0
    if not args.name:
        parser.error("demo: a demo name or --list is required")
    try:
        mod = demos.load(args.name)
    except ValueError as exc:
        parser.error(str(exc))
    metrics = mod.run()
    if args.plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("--plot needs matplotlib: pip install 'flexctl[plot]'", file=sys.stderr)
            return 2
        mod.plot(metrics, args.plot)
    if args.json:
        print(json.dumps(metrics))
    else:
        print(mod.report(metrics))
        if args.plot:
            print(f"plot written to {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
