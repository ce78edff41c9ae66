"""Builds the C++ tests with the cmake of the test environment and runs them.

The build itself is a test: every header compiles alone and every controller is instantiated for
float and double with -Wall -Wextra -Werror -fno-exceptions -fno-rtti (cpp/tests/CMakeLists.txt).
"""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.slow  # the C++ build (cpp_build)


def test_cpp_tests_pass(cpp_test_run):
    proc = cpp_test_run
    assert proc.returncode == 0, proc.stdout
    assert "0 failed checks" in proc.stdout
    assert "[FAIL]" not in proc.stdout
    assert proc.stdout.count("[ ok ]") >= 30
