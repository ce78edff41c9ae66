# The numbered examples, each a C++ program NN_name.cpp mirrored by NN_name.py (same numbers, same output;
# tests/test_examples.py runs both and compares them):
#   cmake -S examples -B build/examples && cmake --build build/examples && build/examples/01_impulse_shaper
#   python examples/01_impulse_shaper.py
# Uses an installed flexctl (find_package) when there is one, else the source tree next to this folder.
cmake_minimum_required(VERSION 3.18)
project(flexctl_examples_mirrored LANGUAGES CXX)

if(NOT TARGET flexctl::flexctl)
  find_package(flexctl CONFIG QUIET)
  if(NOT flexctl_FOUND)
    add_subdirectory(${CMAKE_CURRENT_LIST_DIR}/../cpp flexctl)
  endif()
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

file(GLOB FLEXCTL_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/[0-9][0-9]_*.cpp)
foreach(src IN LISTS FLEXCTL_EXAMPLES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE flexctl::flexctl)
  target_compile_options(${name} PRIVATE -Wall -Wextra -fno-exceptions -fno-rtti)
endforeach()
