# A firmware-like project outside flexctl's tree (tests/test_cmake_package.py, tests/test_export.py):
#   -DFLEXCTL_CONSUMER=package       find_package(flexctl CONFIG REQUIRED) (after cmake --install)
#   -DFLEXCTL_CONSUMER=subdirectory  add_subdirectory(<flexctl>/cpp), -DFLEXCTL_SOURCE_DIR=<flexctl>/cpp
# It builds `consumer` (one header, prints flexctl's version) and, with -DFLEXCTL_EXPORT_DIR=<dir> holding
# double/ and float/ headers written by flexctl.export.cpp, export_check_double and export_check_float.
cmake_minimum_required(VERSION 3.18)
project(flexctl_consumer LANGUAGES CXX)

set(FLEXCTL_CONSUMER "package" CACHE STRING "package or subdirectory")
if(FLEXCTL_CONSUMER STREQUAL "package")
  find_package(flexctl 0.1 CONFIG REQUIRED)
  set(_version "${flexctl_VERSION}")
else()
  add_subdirectory(${FLEXCTL_SOURCE_DIR} flexctl)
  set(_version "subdirectory")
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE flexctl::flexctl)
target_compile_definitions(consumer PRIVATE FLEXCTL_FOUND_VERSION="${_version}")
target_compile_options(consumer PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)

if(FLEXCTL_EXPORT_DIR)
  foreach(scalar double float)
    add_executable(export_check_${scalar} ${CMAKE_CURRENT_LIST_DIR}/../cpp_export/export_check.cpp)
    target_include_directories(export_check_${scalar} PRIVATE ${FLEXCTL_EXPORT_DIR}/${scalar})
    target_link_libraries(export_check_${scalar} PRIVATE flexctl::flexctl)
    target_compile_definitions(export_check_${scalar} PRIVATE EIGEN_NO_DEBUG)
    target_compile_options(export_check_${scalar} PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
  endforeach()
endif()
