# pamctl_configure_target(<target>): warnings, -march and sanitizers for one of our own targets.
function(pamctl_configure_target target)
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "INTERFACE_LIBRARY")
    return()
  endif()
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(PAMCTL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(PAMCTL_MARCH)
    target_compile_options(${target} PRIVATE -march=${PAMCTL_MARCH})
  endif()
  if(PAMCTL_SANITIZE)
    # GCC 12 with sanitizers and -march=native reports false (maybe-)uninitialized values inside
    # Eigen's AVX-512 kernels; keep them visible as warnings but not fatal in these builds only.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE -Wno-error=maybe-uninitialized
                                               -Wno-error=uninitialized)
    endif()
    target_compile_options(${target} PRIVATE -fsanitize=${PAMCTL_SANITIZE} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${PAMCTL_SANITIZE})
  endif()
endfunction()

# pamctl_add_library(<name> <export-name> SOURCES ... ): a component library with the usual
# properties; the alias pamctl::<export-name> is what users link.
function(pamctl_add_library name export_name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  add_library(pamctl::${export_name} ALIAS ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${export_name}
                                           OUTPUT_NAME ${name})
  pamctl_configure_target(${name})
  install(TARGETS ${name} EXPORT pamctlTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# pamctl_install_headers(<target> [DIRECTORY <subdir>] [FILES <file>...]): installs the public
# headers a component owns: include/pamctl/<subdir>/ whole and the named files directly in
# include/pamctl/. Each component installs only its own headers.
function(pamctl_install_headers target)
  cmake_parse_arguments(ARG "" "DIRECTORY" "FILES" ${ARGN})
  set(_inc ${PROJECT_SOURCE_DIR}/include/pamctl)
  if(ARG_DIRECTORY)
    install(DIRECTORY ${_inc}/${ARG_DIRECTORY} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pamctl)
  endif()
  foreach(f ${ARG_FILES})
    if(NOT EXISTS ${_inc}/${f})
      message(FATAL_ERROR "pamctl_install_headers(${target}): no header include/pamctl/${f}")
    endif()
    install(FILES ${_inc}/${f} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pamctl)
  endforeach()
endfunction()
