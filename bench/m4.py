"""Cortex-M4F instructions per step of every controller (cpp/firmware/m4_bench.cpp) under QEMU, and the
size-probe bytes (cpp/firmware/sizes.py), for bench/run.py.

Method: QEMU mps2-an386 with ``-icount shift=0`` advances its virtual clock by exactly 1 ns per executed
guest instruction; SysTick, clocked from the processor clock, counts that clock. The image calibrates
ticks per instruction on a loop of known length (2 instructions per iteration), times kSteps steps of
each controller and an empty wrapper of the same shape, and this module reports
(ticks(case) - ticks(empty)) / steps / (ticks per instruction). QEMU does not model cycles (no
pipeline, flash wait states or FPU latencies): the figure is executed instructions, not time.
Needs arm-none-eabi-g++ and qemu-system-arm; without them every value is None.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "cpp" / "firmware"
sys.path.insert(0, str(FIRMWARE))
import run_qemu  # noqa: E402  (cmake/eigen discovery and the QEMU command line of the firmware tests)
import sizes  # noqa: E402

def size_probe(row: str, probes: dict[str, tuple[str, str]]) -> str | None:
    """The size probe of a bench row (sizes.probes(): probe -> (stem, Class)): the probe of the same name, else
    the one probe of the row's controller (the stem its name starts with; the probe's capacities are its own)."""
    if row in probes:
        return row
    of = [p for p, (stem, _) in probes.items() if row == stem or row.startswith(stem + "_")]
    return of[0] if len(of) == 1 else None


def missing_tools() -> list[str]:
    return run_qemu.missing_target_tools()


def build(build_dir: Path) -> Path:
    """Configure cpp/examples for the target and build m4_bench.elf and the size probes only."""
    cmake = run_qemu.find_cmake()
    cmd = [cmake, "-S", str(run_qemu.EXAMPLES), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
           f"-DCMAKE_TOOLCHAIN_FILE={run_qemu.TOOLCHAIN}"]
    eigen = run_qemu.find_eigen_dir()
    if eigen:
        cmd.append(f"-DEigen3_DIR={eigen}")
    if not (build_dir / "CMakeCache.txt").exists() and shutil.which("ninja"):
        cmd += ["-G", "Ninja"]
    subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    targets = ["m4_bench"] + [f"size_{p}" for p in ["baseline", *sizes.probes(build_dir / "firmware")]]
    subprocess.run([cmake, "--build", str(build_dir), "--target", *targets], check=True, stdout=subprocess.PIPE,
                   stderr=subprocess.STDOUT)
    return build_dir / "firmware" / "m4_bench.elf"


def parse(text: str) -> dict[str, float]:
    """Instructions per step by case name, from the image's output (the empty wrapper subtracted)."""
    calib = re.search(r"calib ticks=(\d+) instructions=(\d+)", text)
    if not calib or "result=PASS" not in text:
        raise RuntimeError(f"m4_bench did not pass:\n{text[-2000:]}")
    ticks_per_instruction = int(calib.group(1)) / int(calib.group(2))
    cases = {m.group(1): (int(m.group(2)), int(m.group(3)))
             for m in re.finditer(r"case name=(\S+) steps=(\d+) ticks=(\d+)", text)}
    steps0, empty = cases.pop("empty")
    return {name: (ticks - empty * steps / steps0) / steps / ticks_per_instruction
            for name, (steps, ticks) in cases.items()}


def measure(build_dir: Path) -> dict:
    """{"instructions": {row: float}, "sizes": {row: {text, data, bss, instance}}, "method": str};
    None values when a tool is missing."""
    missing = missing_tools()
    if missing:
        print(f"note: {'/'.join(missing)} not found: m4_instructions and the M4 sizes are left null")
        return {"instructions": {}, "sizes": {}, "missing": missing}
    elf = build(build_dir)
    cmd = run_qemu.qemu_command(elf)
    cmd[1:1] = ["-icount", "shift=0"]
    rc, text = run_qemu.run_program(cmd, timeout=600)
    if rc != 0:
        raise RuntimeError(f"m4_bench exit {rc}:\n{text[-2000:]}")
    instructions = parse(text)
    by_probe = {r["probe"]: r for r in sizes.measure(build_dir)}
    of = {p: (r["stem"], r["controller"]) for p, r in by_probe.items()}
    return {"instructions": instructions,
            "sizes": {row: by_probe.get(size_probe(row, of)) for row in instructions}, "missing": []}

