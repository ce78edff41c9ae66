# C++ tests: one binary with every test_*.cpp, built with the embedded flags
# (-fno-exceptions -fno-rtti -Wall -Wextra -Werror), plus the malloc-counting
# allocator unless a sanitizer owns malloc (FLEXCTL_SANITIZE).
option(FLEXCTL_SANITIZE "Build the tests with ASan + UBSan" OFF)

set(FLEXCTL_STRICT_FLAGS -Wall -Wextra -Werror -fno-exceptions -fno-rtti)

file(GLOB FLEXCTL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/test_*.cpp)
add_executable(flexctl_tests support/test_main.cpp ${FLEXCTL_TEST_SOURCES})
target_include_directories(flexctl_tests PRIVATE support)
target_link_libraries(flexctl_tests PRIVATE flexctl::flexctl)
target_compile_options(flexctl_tests PRIVATE ${FLEXCTL_STRICT_FLAGS})
if(FLEXCTL_SANITIZE)
  target_compile_options(flexctl_tests PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(flexctl_tests PRIVATE -fsanitize=address,undefined)
  target_compile_definitions(flexctl_tests PRIVATE FLEXCTL_NO_ALLOC_COUNTER=1)
else()
  target_sources(flexctl_tests PRIVATE support/alloc_counter.cpp)
endif()
add_test(NAME flexctl_tests COMMAND flexctl_tests)

# Unity groups: the files of a group compile as one translation unit, so Eigen is parsed, and a controller
# instantiated by several files is compiled, once per group instead of once per file (a third less CPU for this
# target, with or without the sanitizers). Files of one group must not define the same name at namespace scope
# (their anonymous namespaces merge): a "redefinition of" error in Unity/unity_*.cxx means moving a file to
# another group. A file in no group compiles alone. -DFLEXCTL_TESTS_UNITY=OFF compiles every file alone.
option(FLEXCTL_TESTS_UNITY "Compile the C++ test files in unity groups" ON)
if(FLEXCTL_TESTS_UNITY)
  set(_unity_groups
      "test_smcpe test_no_heap test_repetitive_learning_smc"
      "test_state_feedback test_mirror_descent_ism test_soak_determinism"
      "test_preisach test_cnia test_command_table test_time_optimal_trajectory test_impulse_shaper")
  set(_g 0)
  foreach(_group IN LISTS _unity_groups)
    separate_arguments(_files UNIX_COMMAND "${_group}")
    foreach(_f IN LISTS _files)
      if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/${_f}.cpp)
        set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/${_f}.cpp PROPERTIES UNITY_GROUP g${_g})
      endif()
    endforeach()
    math(EXPR _g "${_g} + 1")
  endforeach()
  set_target_properties(flexctl_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
endif()

# Every public header compiled on its own with the embedded flags, float and double, at -O1: the test
# binary covers -O3, and -O1 is where GCC's -Wmaybe-uninitialized sees different paths (a firmware
# build at -O1 -Werror must not break). Nothing here is linked or run.
file(GLOB FLEXCTL_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/../include/flexctl/*.hpp)
set(_checks "")
foreach(h IN LISTS FLEXCTL_HEADERS)
  get_filename_component(_n ${h} NAME_WE)
  set(_src ${CMAKE_CURRENT_BINARY_DIR}/header_check_${_n}.cpp)
  file(WRITE ${_src} "#include \"flexctl/${_n}.hpp\"\n#include \"flexctl/${_n}.hpp\"\n")
  list(APPEND _checks ${_src})
endforeach()
add_library(flexctl_header_check OBJECT ${_checks} ${CMAKE_CURRENT_LIST_DIR}/strict_instantiations.cpp)
target_link_libraries(flexctl_header_check PRIVATE flexctl::flexctl)
target_compile_options(flexctl_header_check PRIVATE ${FLEXCTL_STRICT_FLAGS} -Wshadow -Wconversion -Wno-sign-conversion -O1)
