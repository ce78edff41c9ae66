#!/usr/bin/env python3
"""Flash/RAM cost of each flexctl controller on a Cortex-M4F (Python 3 stdlib only).

Reads the size probes of a target build (cpp/firmware/size_probe.cpp, one controller per ELF,
linked with --gc-sections) with ``arm-none-eabi-size`` and subtracts the baseline probe (startup and
an empty main), so each row is what that controller adds: its code and constants (.text), its
initialised statics (.data) and zeroed statics (.bss). ``instance`` is sizeof the static controller
object (``arm-none-eabi-nm -S``), wherever it landed. The probes are those of every controller of
FLEXCTL_CONTROLLERS (cpp/include/flexctl/flexctl.hpp), each defined in its bench case
(cpp/tests/support/bench_cases.hpp, FLEXCTL_SIZE_PROBES_<stem>); cpp/firmware/CMakeLists.txt reads both
and lists the probes it built in size_probes.txt, which this module reads.

    python3 cpp/firmware/sizes.py BUILD_DIR [--json FILE]

BUILD_DIR is the cmake build directory of the target configuration (the one made with
``-DCMAKE_TOOLCHAIN_FILE=cpp/firmware/arm-none-eabi.cmake``). The table of README.md's section
"Sizes (Cortex-M4F ...)" is this module's output.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

#: the list of probes CMakeLists.txt writes beside the ELFs: "probe stem Class" per line
MANIFEST = "size_probes.txt"


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise FileNotFoundError(f"{name} not found on PATH")
    return path


def _berkeley(elf: Path) -> tuple[int, int, int]:
    """(text, data, bss) of an ELF as arm-none-eabi-size reports them (text includes .rodata)."""
    out = subprocess.run([_tool("arm-none-eabi-size"), str(elf)], check=True, capture_output=True, text=True).stdout
    fields = out.strip().splitlines()[-1].split()
    return int(fields[0]), int(fields[1]), int(fields[2])


def _instance_bytes(elf: Path) -> int | None:
    """Size of the g_probe object, or None (baseline)."""
    out = subprocess.run([_tool("arm-none-eabi-nm"), "-S", "-C", str(elf)], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[-1] == "g_probe":
            return int(parts[1], 16)
    return None


def find_probe_dir(build_dir: Path) -> Path:
    for candidate in (build_dir / "firmware", build_dir):
        if (candidate / "size_baseline.elf").is_file():
            return candidate
    raise FileNotFoundError(f"no size_baseline.elf under {build_dir} (build the target configuration first)")


def probes(probe_dir: Path) -> dict[str, tuple[str, str]]:
    """probe -> (stem, Class) of the controller it instantiates, from the manifest of a configured build
    (build/firmware/size_probes.txt), in the registry's order."""
    out = {}
    for line in (Path(probe_dir) / MANIFEST).read_text().splitlines():
        if line.strip():
            probe, stem, cls = line.split()
            out[probe] = (stem, cls)
    return out


def measure(build_dir: Path) -> list[dict]:
    """One dict per probe: probe, stem, controller (its class), text, data, bss (bytes beyond the baseline),
    instance."""
    probe_dir = find_probe_dir(Path(build_dir))
    base = _berkeley(probe_dir / "size_baseline.elf")
    rows = []
    for probe, (stem, cls) in probes(probe_dir).items():
        elf = probe_dir / f"size_{probe}.elf"
        text, data, bss = (a - b for a, b in zip(_berkeley(elf), base))
        rows.append({"probe": probe, "stem": stem, "controller": cls, "text": text, "data": data, "bss": bss,
                     "instance": _instance_bytes(elf), "elf": str(elf)})
    return rows


def format_table(rows: list[dict]) -> str:
    """Markdown table of the rows of measure() (the probes' capacities: their cases in bench_cases.hpp)."""
    lines = [
        "| probe (Cortex-M4F, -O2) | controller | .text B | .data B | .bss B | sizeof instance B |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        inst = "-" if r["instance"] is None else str(r["instance"])
        lines.append(f"| {r['probe']} | {r['controller']} | {r['text']} | {r['data']} | {r['bss']} | {inst} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build_dir", type=Path, help="cmake build directory of the target configuration")
    ap.add_argument("--json", type=Path, help="also write the rows as JSON")
    args = ap.parse_args(argv)
    try:
        rows = measure(args.build_dir)
    except (FileNotFoundError, subprocess.CalledProcessError) as exc:
        print(f"sizes.py: {exc}", file=sys.stderr)
        return 1
    print(format_table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
