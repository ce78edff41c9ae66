# Python extension flexctl._core (scikit-build-core + pybind11) over the
# header-only core in cpp/.
cmake_minimum_required(VERSION 3.18)
project(${SKBUILD_PROJECT_NAME} VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)

set(PYBIND11_FINDPYTHON ON)
find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

add_subdirectory(cpp)

file(GLOB FLEXCTL_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/bindings/*.cpp)
pybind11_add_module(_core MODULE ${FLEXCTL_BINDINGS})
target_link_libraries(_core PRIVATE flexctl::flexctl)
# pybind11 and Eigen parsed once for the 12 binding files (about 2 CPU s less per file; the code is the same).
target_precompile_headers(_core PRIVATE <pybind11/numpy.h> <pybind11/pybind11.h> <Eigen/Core>)
# No fused multiply-add: the core and the Python references make the same roundings, hence the same discrete
# decisions (merge, branch, saturation), on every CPU (GCC contracts by default where the ISA has FMA).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_core PRIVATE -ffp-contract=off)
endif()
# The extension under ASan + UBSan (tests/test_sanitizers.py runs Python against it with libasan preloaded).
option(FLEXCTL_SANITIZE_MODULE "Build _core with ASan + UBSan" OFF)
if(FLEXCTL_SANITIZE_MODULE)
  target_compile_options(_core PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(_core PRIVATE -fsanitize=address,undefined)
endif()
install(TARGETS _core DESTINATION flexctl)
