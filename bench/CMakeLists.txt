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
