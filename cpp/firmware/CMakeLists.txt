# Cortex-M4F images for QEMU mps2-an386 (added by cpp/examples/CMakeLists.txt
# when the arm-none-eabi toolchain file is in use).
#   firmware_loop.elf     the example loop, printf through newlib's semihosting
#   size_<probe>.elf      one controller each, for sizes.py (never run)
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

# Size probes: FLEXCTL_PROBE picks the controller (0 = baseline, startup only).
set(FLEXCTL_PROBES baseline impulse_shaper smcpe_1x4 smcpe_3x2 time_optimal_trajectory preisach_cnia mirror_descent_ism_3 repetitive_learning_smc
    state_feedback_4 command_table_5)
list(LENGTH FLEXCTL_PROBES _n)
math(EXPR _last "${_n} - 1")
foreach(_i RANGE ${_last})
  list(GET FLEXCTL_PROBES ${_i} _probe)
  add_executable(size_${_probe} ${CMAKE_CURRENT_LIST_DIR}/size_probe.cpp)
  target_link_libraries(size_${_probe} PRIVATE flexctl::flexctl)
  target_compile_definitions(size_${_probe} PRIVATE FLEXCTL_PROBE=${_i} ${FLEXCTL_EXAMPLE_DEFINES})
  target_compile_options(size_${_probe} PRIVATE ${FLEXCTL_EXAMPLE_FLAGS})
  flexctl_cm4f_image(size_${_probe} nosys)
endforeach()

# Instructions per step of every controller under QEMU -icount (bench/m4.py runs it).
add_executable(m4_bench ${CMAKE_CURRENT_LIST_DIR}/m4_bench.cpp)
target_link_libraries(m4_bench PRIVATE flexctl::flexctl)
target_include_directories(m4_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../tests/support)
target_compile_definitions(m4_bench PRIVATE ${FLEXCTL_EXAMPLE_DEFINES})
target_compile_options(m4_bench PRIVATE ${FLEXCTL_EXAMPLE_FLAGS})
flexctl_cm4f_image(m4_bench rdimon)
