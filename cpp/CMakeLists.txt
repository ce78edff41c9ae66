# flexctl core: header-only, C++17 + Eigen. Usable with add_subdirectory(cpp)
# and no Python at all: link flexctl::flexctl.
cmake_minimum_required(VERSION 3.18)
project(flexctl_core LANGUAGES CXX)

include(${CMAKE_CURRENT_LIST_DIR}/cmake/FlexctlEigen.cmake)

add_library(flexctl INTERFACE)
add_library(flexctl::flexctl ALIAS flexctl)
target_include_directories(flexctl INTERFACE ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(flexctl INTERFACE Eigen3::Eigen)
target_compile_features(flexctl INTERFACE cxx_std_17)

option(FLEXCTL_BUILD_TESTS "Build the C++ tests" OFF)
if(FLEXCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
