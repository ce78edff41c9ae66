# cmake --install: the headers, the flexctl::flexctl target and a relocatable CMake package
#   <prefix>/include/flexctl/*.hpp
#   <prefix>/lib/cmake/flexctl/flexctlConfig.cmake, flexctlConfigVersion.cmake, flexctlTargets.cmake,
#   FlexctlEigen.cmake (the same Eigen search as the source tree: a system Eigen or cmeel-eigen).
include(CMakePackageConfigHelpers)
set(FLEXCTL_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/flexctl" CACHE STRING "Where flexctlConfig.cmake goes")

install(DIRECTORY ${CMAKE_CURRENT_LIST_DIR}/../include/flexctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(TARGETS flexctl EXPORT flexctlTargets)
install(EXPORT flexctlTargets NAMESPACE flexctl:: DESTINATION ${FLEXCTL_INSTALL_CMAKEDIR})

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/flexctlConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/flexctlConfig.cmake
                              INSTALL_DESTINATION ${FLEXCTL_INSTALL_CMAKEDIR})
# header-only: any architecture; a newer minor release is accepted, not a new major one
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/flexctlConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/flexctlConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/flexctlConfigVersion.cmake
              ${CMAKE_CURRENT_LIST_DIR}/FlexctlEigen.cmake
        DESTINATION ${FLEXCTL_INSTALL_CMAKEDIR})
