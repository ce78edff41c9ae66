"""The bench's exact counts, recorded per row and compared between two trees: callgrind instructions per step
and per batch sample (bench/bench.cpp), Cortex-M4F instructions per step under QEMU -icount (bench/m4.py,
cpp/firmware/m4_bench.cpp) and the size-probe bytes (cpp/firmware/sizes.py). Unlike the timings, these are
the same on every run of the same build, so a change of the code shows in them exactly.

    python bench/compare_counts.py --record OUT.json [--build DIR] [--root TREE] [--samples N]
    python bench/compare_counts.py OLD.json NEW.json [--renamed OLD_ROW=NEW_ROW ...]

--record builds TREE's bench and firmware (default: this checkout) into DIR and writes the counts;
TREE's own bench/run.py, bench/m4.py and cpp/firmware/sizes.py measure them (so an older checkout is
recorded with its own code). The comparison prints every row, old -> new (--renamed: a row of OLD compared
with the row of another name in NEW), and exits 1 if any count of a row present in both grew.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the counts compared, by section: (section, field, "lower is better")
FIELDS = (("callgrind", "step"), ("callgrind", "batch"), ("m4", "instructions"),
          ("sizes", "text"), ("sizes", "data"), ("sizes", "bss"), ("sizes", "instance"))


def _load(path: Path, name: str):
    """The module at `path`, loaded under `name` (its own directory first on sys.path, for its siblings)."""
    sys.path.insert(0, str(path.parent))
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def record(tree: Path, build: Path, samples: int) -> dict:
    """Every count of `tree`, measured by that tree's own bench modules, built into `build`."""
    from flexctl import _devtools

    run = _load(tree / "bench" / "run.py", "bench_run")
    m4 = _load(tree / "bench" / "m4.py", "m4")
    _devtools.cmake_build(tree / "bench", build / "bench")
    counts = run.callgrind(build / "bench" / "bench_flexctl", samples)
    callgrind: dict = {}
    for fn, c in counts.items():
        kind, _, row = fn.partition("_")
        callgrind.setdefault(row, {})[kind] = c["Ir"]
    target = m4.measure(build / "cm4f")
    sizes = {Path(r["elf"]).stem.removeprefix("size_"): {k: r[k] for k in ("controller", "text", "data", "bss",
                                                                           "instance")}
             for r in m4.sizes.measure(build / "cm4f")}
    commit = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
    return {"tree": str(tree), "commit": commit.strip() or None, "callgrind_samples": samples,
            "callgrind": callgrind, "m4": {row: {"instructions": v} for row, v in target["instructions"].items()},
            "sizes": sizes, "m4_missing": target.get("missing", [])}


def _fmt(v) -> str:
    return "-" if v is None else (f"{v:.2f}" if isinstance(v, float) else str(v))


def compare(old: dict, new: dict, renamed: dict[str, str] | None = None) -> tuple[list[str], bool]:
    """The lines of the per-row table (old -> new for every field), and whether no count grew. `renamed`:
    old row -> its name in `new`."""
    lines, ok = [], True
    old = {section: {(renamed or {}).get(row, row): v for row, v in rows.items()} if isinstance(rows, dict) else rows
           for section, rows in old.items()}
    for section in ("callgrind", "m4", "sizes"):
        fields = [f for s, f in FIELDS if s == section]
        rows = list(old.get(section, {})) + [r for r in new.get(section, {}) if r not in old.get(section, {})]
        lines.append(f"== {section} ({', '.join(fields)}): old -> new")
        for row in rows:
            a, b = old.get(section, {}).get(row), new.get(section, {}).get(row)
            cells = []
            for f in fields:
                va, vb = (a or {}).get(f), (b or {}).get(f)
                if va is None and vb is None:
                    continue
                mark = ""
                if va is not None and vb is not None:
                    mark = " same" if abs(vb - va) < 5e-3 else (" better" if vb < va else " WORSE")
                    ok = ok and vb < va + 5e-3
                cells.append(f"{f} {_fmt(va)} -> {_fmt(vb)}{mark}")
            status = "" if a and b else (" (new row)" if b else " (row gone)")
            lines.append(f"  {row:32s} " + "; ".join(cells) + status)
    return lines, ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path, help="OLD.json NEW.json to compare")
    ap.add_argument("--record", type=Path, metavar="OUT", help="measure a tree and write its counts to OUT")
    ap.add_argument("--root", type=Path, default=ROOT, help="the tree to record (default: this checkout)")
    ap.add_argument("--build", type=Path, help="build directory (default: a temporary one)")
    ap.add_argument("--renamed", action="append", default=[], metavar="OLD=NEW",
                    help="a row of OLD.json that NEW.json has under another name")
    ap.add_argument("--samples", type=int, default=16384, help="callgrind samples per case (bench/run.py's full run)")
    args = ap.parse_args(argv)
    if args.record:
        build = args.build or Path(tempfile.mkdtemp(prefix="flexctl-counts-"))
        data = record(args.root.resolve(), build, args.samples)
        args.record.write_text(json.dumps(data, indent=2) + "\n")
        print(f"wrote {args.record}: {len(data['callgrind'])} callgrind rows, {len(data['m4'])} M4 rows, "
              f"{len(data['sizes'])} size probes")
        return 0
    if len(args.files) != 2:
        ap.error("give OLD.json NEW.json, or --record OUT.json")
    old, new = (json.loads(p.read_text()) for p in args.files)
    lines, ok = compare(old, new, dict(r.split("=", 1) for r in args.renamed))
    print("\n".join(lines))
    print("same or better on every row" if ok else "WORSE on some row")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
