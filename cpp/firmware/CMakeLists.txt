# Cortex-M4F images for QEMU mps2-an386 (added by cpp/examples/CMakeLists.txt
# when the arm-none-eabi toolchain file is in use).
#   firmware_loop.elf     the example loop, printf through newlib's semihosting
#   size_<probe>.elf      one controller each, for sizes.py (never run); size_probes.txt lists them
#   m4_bench.elf          instructions per step of every controller (bench/m4.py)
enable_language(C)  # startup_cm4f.c

set(FLEXCTL_CM4F_LD ${CMAKE_CURRENT_LIST_DIR}/mps2_an386.ld)
add_library(flexctl_cm4f_startup OBJECT ${CMAKE_CURRENT_LIST_DIR}/startup_cm4f.c)
target_compile_options(flexctl_cm4f_startup PRIVATE -Wall -Wextra)

# Our startup and linker script instead of newlib's crt0 (-nostartfiles).
# `libs`: the newlib flavour, e.g. rdimon (semihosting syscalls) or nosys.
function(flexctl_cm4f_image target libs)
  target_sources(${target} PRIVATE $<TARGET_OBJECTS:flexctl_cm4f_startup>)
  set_target_properties(${target} PROPERTIES SUFFIX .elf LINK_DEPENDS ${FLEXCTL_CM4F_LD})
  # The M4 has no SIMD unit Eigen could use; say so rather than rely on detection.
  target_compile_definitions(${target} PRIVATE EIGEN_DONT_VECTORIZE)
  target_link_options(${target} PRIVATE -nostartfiles -T${FLEXCTL_CM4F_LD} --specs=nano.specs --specs=${libs}.specs
                      -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map)
endfunction()

# The loop itself (same source as the host build, Scalar float). nano printf
# needs _printf_float pulled in explicitly for %e.
flexctl_firmware_loop(firmware_loop float)
flexctl_cm4f_image(firmware_loop rdimon)
target_link_options(firmware_loop PRIVATE -u _printf_float)

# Size probes, one ELF each (size_<probe>.elf; size_baseline.elf: startup only): the probes every controller
# of FLEXCTL_CONTROLLERS (flexctl/flexctl.hpp) lists in cpp/tests/support/bench_cases.hpp, on the one line
# `#define FLEXCTL_SIZE_PROBES_<stem>(P) P(probe) ...`. size_probes.txt ("probe stem Class" per line) tells
# sizes.py which ELFs there are.
set(_bench_cases ${CMAKE_CURRENT_LIST_DIR}/../tests/support/bench_cases.hpp)
# (the macro's text: its #define line and the continuation lines after it; then its X(stem, Class) rows)
file(READ ${CMAKE_CURRENT_LIST_DIR}/../include/flexctl/flexctl.hpp _registry)
string(REGEX MATCH "#define FLEXCTL_CONTROLLERS\\(X\\)([^\n]*\\\\\n)*[^\n]*" _registry "${_registry}")
string(REGEX MATCHALL "X\\([a-z0-9_]+, *[A-Za-z0-9_]+\\)" _registry "${_registry}")
file(STRINGS ${_bench_cases} _probe_lines REGEX "^#define FLEXCTL_SIZE_PROBES_")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/../include/flexctl/flexctl.hpp
             ${_bench_cases})
if(NOT _registry)
  message(FATAL_ERROR "no X(stem, Class) rows of FLEXCTL_CONTROLLERS in flexctl/flexctl.hpp")
endif()
set(_manifest "")
add_executable(size_baseline ${CMAKE_CURRENT_LIST_DIR}/size_probe.cpp)
set(_probe_targets size_baseline)
foreach(_row IN LISTS _registry)
  string(REGEX REPLACE "X\\(([a-z0-9_]+), *([A-Za-z0-9_]+)\\)" "\\1;\\2" _row "${_row}")
  list(GET _row 0 _stem)
  list(GET _row 1 _class)
  set(_line "")
  foreach(_l IN LISTS _probe_lines)
    if(_l MATCHES "^#define FLEXCTL_SIZE_PROBES_${_stem}\\(P\\) (.*)")
      set(_line "${CMAKE_MATCH_1}")
    endif()
  endforeach()
  string(REGEX MATCHALL "P\\([a-z0-9_]+\\)" _probes "${_line}")
  if(NOT _probes)
    message(FATAL_ERROR "${_stem} (FLEXCTL_CONTROLLERS) has no size probe: a FLEXCTL_SIZE_PROBES_${_stem} line in ${_bench_cases}")
  endif()
  foreach(_p IN LISTS _probes)
    string(REGEX REPLACE "P\\(([a-z0-9_]+)\\)" "\\1" _probe "${_p}")
    add_executable(size_${_probe} ${CMAKE_CURRENT_LIST_DIR}/size_probe.cpp)
    target_include_directories(size_${_probe} PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../tests/support)
    target_compile_definitions(size_${_probe} PRIVATE FLEXCTL_PROBE_STEM=${_stem} FLEXCTL_PROBE=${_probe})
    list(APPEND _probe_targets size_${_probe})
    string(APPEND _manifest "${_probe} ${_stem} ${_class}\n")
  endforeach()
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/size_probes.txt "${_manifest}")
foreach(_t IN LISTS _probe_targets)
  target_link_libraries(${_t} PRIVATE flexctl::flexctl)
  target_compile_definitions(${_t} PRIVATE ${FLEXCTL_EXAMPLE_DEFINES})
  target_compile_options(${_t} PRIVATE ${FLEXCTL_EXAMPLE_FLAGS})
  flexctl_cm4f_image(${_t} nosys)
endforeach()

# Instructions per step of every controller under QEMU -icount (bench/m4.py runs it).
add_executable(m4_bench ${CMAKE_CURRENT_LIST_DIR}/m4_bench.cpp)
target_link_libraries(m4_bench PRIVATE flexctl::flexctl)
target_include_directories(m4_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../tests/support)
target_compile_definitions(m4_bench PRIVATE ${FLEXCTL_EXAMPLE_DEFINES})
target_compile_options(m4_bench PRIVATE ${FLEXCTL_EXAMPLE_FLAGS})
flexctl_cm4f_image(m4_bench rdimon)
