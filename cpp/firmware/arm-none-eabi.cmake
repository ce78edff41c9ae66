# CMake toolchain for a Cortex-M4F (arm-none-eabi GCC, hard-float ABI,
# single-precision FPU). Use: cmake -S cpp/examples -B build/cm4f
#   -DCMAKE_TOOLCHAIN_FILE=cpp/firmware/arm-none-eabi.cmake -DEigen3_DIR=<.../share/eigen3/cmake>
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
# A bare-metal test program cannot link without our startup and linker
# script, so CMake's compiler checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# fpv4-sp-d16: the M4F FPU is single precision only; double is soft-float,
# which is why the firmware uses Scalar = float.
set(_flexctl_cpu "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
set(CMAKE_C_FLAGS_INIT "${_flexctl_cpu} -O2 -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${_flexctl_cpu} -O2 -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections")
# Keep -O2 for Release too: CMake would append its own -O3 to a *_RELEASE_INIT,
# so the cache entries are seeded here, before the languages are enabled.
set(CMAKE_C_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "C flags for Release")
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "C++ flags for Release")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--gc-sections")

# Programs run on the build machine; libraries/headers come from the
# toolchain's sysroot. Eigen is header-only and target-neutral, so its CMake
# package may come from the host (e.g. pip's cmeel-eigen).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# Tells cpp/examples/CMakeLists.txt to build the firmware image.
set(FLEXCTL_FIRMWARE_CM4F ON)
