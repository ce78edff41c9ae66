"""The C++ test binary built with ASan + UBSan (FLEXCTL_SANITIZE=ON) and run clean.

Own build directory (tests/_builds.py BUILDS["asan_build"]: -Og without debug info, so that it compiles in reasonable
time and the soak is quick); the soak
tests run 1e6 steps here (FLEXCTL_SOAK_STEPS). Any sanitizer report aborts (abort_on_error / halt_on_error)
or prints "runtime error", both of which fail the test; leaks are checked at exit (detect_leaks=1).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # the ASan + UBSan builds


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
    return request.getfixturevalue("asan_build")  # tests/_builds.py: started in the background at collection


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


@pytest.fixture(scope="module")
def sanitize_module_build(tmp_path_factory, request):
    """_core built with ASan + UBSan (tests/_builds.py BUILDS["asan_module_build"]), after the same runtime check."""
    ok, log = _sanitizer_runtime_links(tmp_path_factory.mktemp("asan-module-probe"))
    if not ok:
        pytest.fail("the ASan/UBSan runtime is not installed: `g++ -fsanitize=address,undefined` does not link.\n" + log)
    return request.getfixturevalue("asan_module_build")


# the Python tests that call the bindings in the oddest ways: arguments whose conversion calls back into the
# object, odd argument types and shapes, objects without __init__, NaN/Inf bursts, extreme tables, every
# registry row's contract (fast tier of each: about 90 s under the sanitizers)
ASAN_MODULES = ("test_reentrant_conversion.py", "test_bindings.py", "test_fault_safety.py", "test_extreme_tables.py",
                "test_decision_boundaries.py", "test_contract.py")


def test_python_bindings_clean_under_asan_ubsan(sanitize_module_build, tmp_path, root):
    """The flexctl package with the sanitized _core in place of its own, and those tests run against it in a
    child Python with libasan preloaded (the interpreter itself is not instrumented; PYTHONMALLOC=malloc puts
    its objects where ASan sees them). Leak checking is off: CPython keeps its interned objects to the end."""
    import flexctl

    cxx = os.environ.get("CXX") or shutil.which("g++") or "g++"
    # libstdc++ preloaded too: ASan's __cxa_throw interceptor finds the real one only in a library loaded at start
    # (CPython does not link libstdc++; without it the first C++ exception aborts in an ASan CHECK)
    preload = [subprocess.run([cxx, f"-print-file-name={lib}"], capture_output=True, text=True).stdout.strip()
               for lib in ("libasan.so", "libstdc++.so")]
    assert all(os.path.isabs(p) for p in preload), preload
    pkg = tmp_path / "pkg" / "flexctl"
    shutil.copytree(os.path.dirname(flexctl.__file__), pkg, ignore=shutil.ignore_patterns("_core*.so", "__pycache__"))
    built = sorted(sanitize_module_build.glob("_core*.so"))
    assert built, list(sanitize_module_build.iterdir())
    shutil.copy2(built[0], pkg / built[0].name)
    env = dict(os.environ, LD_PRELOAD=" ".join(preload), PYTHONMALLOC="malloc", PYTHONPATH=str(pkg.parent),
               # allocator_may_return_null: a request beyond any memory (run(10**12)) is numpy's MemoryError, as
               # without ASan, instead of ASan's own abort
               ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:allocator_may_return_null=1", UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")
    cmd = [sys.executable, "-c", "import flexctl._core as c, sys; print(c.__file__)"]
    where = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert where.returncode == 0 and where.stdout.strip().startswith(str(pkg)), where.stdout + where.stderr
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=-m 'not slow'",
           *(str(root / "tests" / m) for m in ASAN_MODULES)]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=1800)
    out = proc.stdout
    assert "ERROR: AddressSanitizer" not in out and "runtime error" not in out, out[-8000:]
    assert proc.returncode == 0, out[-8000:]
    assert " passed" in out and " failed" not in out, out[-3000:]
