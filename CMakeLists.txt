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
install(TARGETS _core DESTINATION flexctl)
