"""Builds the C++ tests with the cmake of the test environment and runs them.

The build itself is a test: every header compiles alone and every controller is instantiated for
float and double with -Wall -Wextra -Werror -fno-exceptions -fno-rtti (cpp/tests/CMakeLists.txt).
"""

from __future__ import annotations

import subprocess


def test_cpp_tests_pass(cpp_build):
    proc = subprocess.run([str(cpp_build / "tests" / "flexctl_tests")], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout
    assert "0 failed checks" in proc.stdout
    for name in ("shaper_no_heap", "shaper_matches_direct_sum_on_random_trains", "shaper_rejects_bad_configs"):
        assert f"[ ok ] {name}" in proc.stdout


def test_strict_flags_object_library_built(cpp_build):
    objs = list(cpp_build.rglob("strict_instantiations.cpp.o"))
    assert objs, "the strict-flags instantiation unit was not compiled"
