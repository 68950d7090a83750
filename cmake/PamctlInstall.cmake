include(CMakePackageConfigHelpers)
set(PAMCTL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pamctl)
install(EXPORT pamctlTargets NAMESPACE pamctl:: DESTINATION ${PAMCTL_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pamctlConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pamctlConfig.cmake INSTALL_DESTINATION ${PAMCTL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pamctlConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pamctlConfig.cmake ${PROJECT_BINARY_DIR}/pamctlConfigVersion.cmake
        DESTINATION ${PAMCTL_CMAKE_DIR})
