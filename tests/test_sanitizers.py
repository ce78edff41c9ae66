"""The C++ test binary built with ASan + UBSan (FLEXCTL_SANITIZE=ON) and run clean.

Own build directory (conftest.BUILDS["asan_build"]: -Og without debug info, so that it compiles in reasonable
time and the soak is quick); the soak
tests run 1e6 steps here (FLEXCTL_SOAK_STEPS). Any sanitizer report aborts (abort_on_error / halt_on_error)
or prints "runtime error", both of which fail the test; leaks are checked at exit (detect_leaks=1).
"""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest



def _sanitizer_runtime_links(tmp_path) -> tuple[bool, str]:
    cxx = os.environ.get("CXX") or shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        return False, "no C++ compiler (g++/c++) on PATH"
    src = tmp_path / "probe.cpp"
    src.write_text("#include <vector>\nint main() { std::vector<int> v(4); return v[1]; }\n")
    proc = subprocess.run([cxx, "-fsanitize=address,undefined", str(src), "-o", str(tmp_path / "probe")],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return proc.returncode == 0, f"{cxx}: {proc.stdout[-2000:]}"


@pytest.fixture(scope="module")
def sanitize_build(tmp_path_factory, request):
    """The ASan + UBSan build, after checking that the sanitizer runtime links at all."""
    probe_dir = tmp_path_factory.mktemp("asan-probe")
    ok, log = _sanitizer_runtime_links(probe_dir)
    if not ok:
        pytest.fail("the ASan/UBSan runtime is not installed: `g++ -fsanitize=address,undefined` does not link "
                    "(install libasan/libubsan for this compiler, e.g. apt-get install libgcc-12-dev).\n" + log)
    return request.getfixturevalue("asan_build")  # conftest.BUILDS: started in the background at collection


def test_cpp_tests_clean_under_asan_ubsan(sanitize_build):
    exe = sanitize_build / "tests" / "flexctl_tests"
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1", FLEXCTL_SOAK_STEPS="1000000")
    env.pop("FLEXCTL_SOAK_SATURATE", None)
    proc = subprocess.run([str(exe)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                          timeout=600)
    out = proc.stdout
    assert proc.returncode == 0, out[-8000:]
    assert "0 failed checks" in out, out[-8000:]
    assert "runtime error" not in out, out[-8000:]
    assert "AddressSanitizer" not in out and "LeakSanitizer" not in out, out[-8000:]
    for name in ("determinism_two_instances_bitwise", "soak_trajectory_counter", "soak_shaper_ring_buffer",
                 "soak_fault_count_saturates"):
        assert f"[ ok ] {name}" in out
