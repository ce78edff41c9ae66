#!/usr/bin/env python3
"""Flash/RAM cost of each flexctl controller on a Cortex-M4F (Python 3 stdlib only).

Reads the size probes of a target build (cpp/firmware/size_probe.cpp, one controller per ELF,
linked with --gc-sections) with ``arm-none-eabi-size`` and subtracts the baseline probe (startup and
an empty main), so each row is what that controller adds: its code and constants (.text), its
initialised statics (.data) and zeroed statics (.bss). ``instance`` is sizeof the static controller
object (``arm-none-eabi-nm -S``), wherever it landed.

    python3 cpp/firmware/sizes.py BUILD_DIR [--json FILE]

BUILD_DIR is the cmake build directory of the target configuration (the one made with
``-DCMAKE_TOOLCHAIN_FILE=cpp/firmware/arm-none-eabi.cmake``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

#: probe name (size_<name>.elf) -> controller it instantiates (keep in step with size_probe.cpp).
PROBES = {
    "impulse_shaper": "ImpulseShaper<float,8,2048>",
    "smcpe_1x4": "Smcpe<float,1,4>",
    "smcpe_3x2": "Smcpe<float,3,2>",
    "time_optimal_trajectory": "TimeOptimalTrajectory<float>",
    "preisach_cnia": "Preisach<float,16,16> + Cnia<float>",
    "mirror_descent_ism_3": "MirrorDescentIsm<float,3>",
    "repetitive_learning_smc": "RepetitiveLearningSmc<float,3,32,256>",
    "state_feedback_4": "StateFeedback<float,4,1,1>",
    "command_table_5": "CommandTable<float,256,5>",
}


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


def measure(build_dir: Path) -> list[dict]:
    """One dict per controller: controller, text, data, bss (bytes beyond the baseline), instance."""
    probe_dir = find_probe_dir(Path(build_dir))
    base = _berkeley(probe_dir / "size_baseline.elf")
    rows = []
    for probe, controller in PROBES.items():
        elf = probe_dir / f"size_{probe}.elf"
        text, data, bss = (a - b for a, b in zip(_berkeley(elf), base))
        rows.append(
            {"controller": controller, "text": text, "data": data, "bss": bss, "instance": _instance_bytes(elf), "elf": str(elf)}
        )
    return rows


def format_table(rows: list[dict]) -> str:
    """Markdown table (the same one cpp/firmware/README.md shows)."""
    lines = [
        "| controller (Cortex-M4F, -O2) | .text B | .data B | .bss B | sizeof instance B |",
        "|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        inst = "-" if r["instance"] is None else str(r["instance"])
        lines.append(f"| {r['controller']} | {r['text']} | {r['data']} | {r['bss']} | {inst} |")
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
