# flexctl core: header-only, C++17 + Eigen. Usable with add_subdirectory(cpp)
# and no Python at all: link flexctl::flexctl. Or install it
#   cmake -S cpp -B build && cmake --install build --prefix /opt/flexctl
# and find_package(flexctl CONFIG REQUIRED) from the firmware project.
cmake_minimum_required(VERSION 3.18)
# the version of the Python package (python/flexctl/__init__.py; tests/test_cmake_package.py checks they agree)
project(flexctl_core VERSION 0.1.0 LANGUAGES CXX)
include(GNUInstallDirs)

include(${CMAKE_CURRENT_LIST_DIR}/cmake/FlexctlEigen.cmake)

add_library(flexctl INTERFACE)
add_library(flexctl::flexctl ALIAS flexctl)
target_include_directories(flexctl INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_LIST_DIR}/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(flexctl INTERFACE Eigen3::Eigen)
target_compile_features(flexctl INTERFACE cxx_std_17)

# Install rules: on when cpp/ is the top-level project (not when the Python extension or a
# firmware project adds it as a subdirectory, unless asked).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(_flexctl_top ON)
else()
  set(_flexctl_top OFF)
endif()
option(FLEXCTL_INSTALL "Install the headers and the CMake package (flexctlConfig.cmake)" ${_flexctl_top})
if(FLEXCTL_INSTALL)
  include(${CMAKE_CURRENT_LIST_DIR}/cmake/FlexctlInstall.cmake)
endif()

option(FLEXCTL_BUILD_TESTS "Build the C++ tests" OFF)
if(FLEXCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
