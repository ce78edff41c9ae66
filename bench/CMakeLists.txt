# Native microbenchmark of every controller's step(): optimised and with
# symbols, so that callgrind can count the instructions of one step.
cmake_minimum_required(VERSION 3.18)
project(flexctl_bench LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_subdirectory(${CMAKE_CURRENT_LIST_DIR}/../cpp ${CMAKE_CURRENT_BINARY_DIR}/flexctl)
add_executable(bench_flexctl bench.cpp)
target_include_directories(bench_flexctl PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../cpp/tests/support)
target_link_libraries(bench_flexctl PRIVATE flexctl::flexctl)
target_compile_options(bench_flexctl PRIVATE -O3 -g -Wall -Wextra -fno-exceptions -fno-rtti)
# GCC inlines within a budget for the whole translation unit (inline-unit-growth, 40 % by default), so a
# controller's count moved with the size of the other cases in this file: cnia_g32_m16 counted 881 or 925
# instructions per step, with the same Cnia and Preisach code, as the cases were regrouped, one
# Preisach::everett call inlined into Cnia::search or not. At 100 the budget no longer binds this file (100
# and 400 give the same count for every row), so each count is the controller's own.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(bench_flexctl PRIVATE --param=inline-unit-growth=100)
endif()
