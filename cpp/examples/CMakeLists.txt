# flexctl examples. Standalone (cmake -S cpp/examples -B build/examples) or
# added from a parent that already provides flexctl::flexctl.
#   host:   firmware_loop (Scalar float) and firmware_loop_double
#   target: with -DCMAKE_TOOLCHAIN_FILE=cpp/firmware/arm-none-eabi.cmake,
#           firmware_loop.elf and the size probes (cpp/firmware/CMakeLists.txt)
cmake_minimum_required(VERSION 3.18)
project(flexctl_examples LANGUAGES CXX)

if(NOT TARGET flexctl::flexctl)
  add_subdirectory(${CMAKE_CURRENT_LIST_DIR}/.. flexctl_core)
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# EIGEN_NO_DEBUG: no asserts in the loop. EIGEN_NO_MALLOC: Eigen asserts on a
# heap allocation, but only in builds with asserts, so the examples also
# count malloc/calloc/realloc calls through the linker (--wrap, FLEXCTL_COUNT_HEAP).
set(FLEXCTL_EXAMPLE_DEFINES EIGEN_NO_DEBUG EIGEN_NO_MALLOC)
set(FLEXCTL_EXAMPLE_FLAGS -Wall -Wextra -fno-exceptions -fno-rtti)

# Adds the loop as `target` with the given Scalar; heap counting needs a
# GNU-style linker (not Apple ld, not MSVC).
function(flexctl_firmware_loop target scalar)
  add_executable(${target} ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/firmware_loop.cpp)
  target_link_libraries(${target} PRIVATE flexctl::flexctl)
  target_compile_definitions(${target} PRIVATE ${FLEXCTL_EXAMPLE_DEFINES} FLEXCTL_SCALAR=${scalar})
  target_compile_options(${target} PRIVATE ${FLEXCTL_EXAMPLE_FLAGS})
  if(NOT APPLE AND NOT MSVC)
    target_compile_definitions(${target} PRIVATE FLEXCTL_COUNT_HEAP=1)
    target_link_options(${target} PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
  endif()
endfunction()

if(FLEXCTL_FIRMWARE_CM4F)
  add_subdirectory(${CMAKE_CURRENT_LIST_DIR}/../firmware firmware)
else()
  flexctl_firmware_loop(firmware_loop float)
  flexctl_firmware_loop(firmware_loop_double double)
endif()
