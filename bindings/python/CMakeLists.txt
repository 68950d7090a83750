# The `pamctl` Python package: the compiled extension pamctl._pamctl plus the pure-Python
# modules in pamctl/ (plots, report, converters). The build tree holds a usable package at
# <build>/bindings/python/pamctl (PYTHONPATH=<build>/bindings/python); `cmake --install` puts
# it into <prefix>/${PAMCTL_PYTHON_INSTALL_DIR}/pamctl.
set(PAMCTL_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Folder (relative to the install prefix) that receives the pamctl Python package")

set(_pkg_dir ${CMAKE_CURRENT_BINARY_DIR}/pamctl)
file(MAKE_DIRECTORY ${_pkg_dir})

file(GLOB _binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no LTO (a slow link on a shared 2-core machine) and no stripping.
pybind11_add_module(pamctl_python MODULE NO_EXTRAS ${_binding_sources})
target_link_libraries(pamctl_python PRIVATE pamctl::pamctl)
# pamctl.RigNode serves a Plant on Fast DDS when pamctl has that transport.
if(TARGET pamctl_transport_fastdds)
  target_link_libraries(pamctl_python PRIVATE pamctl_transport_fastdds)
  target_compile_definitions(pamctl_python PRIVATE PAMCTL_HAVE_FASTDDS=1)
endif()
pamctl_configure_target(pamctl_python)
set_target_properties(pamctl_python PROPERTIES
  OUTPUT_NAME _pamctl
  LIBRARY_OUTPUT_DIRECTORY ${_pkg_dir}
  CXX_VISIBILITY_PRESET hidden)

# The pure-Python files: symlinked into the build-tree package so edits show up at once.
file(GLOB _py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pamctl/*.py)
foreach(f ${_py_files})
  get_filename_component(_name ${f} NAME)
  file(CREATE_LINK ${f} ${_pkg_dir}/${_name} SYMBOLIC)
endforeach()

# Installed, the extension finds pamctl's libraries in <prefix>/${CMAKE_INSTALL_LIBDIR}.
file(RELATIVE_PATH _rel_lib /${PAMCTL_PYTHON_INSTALL_DIR}/pamctl /${CMAKE_INSTALL_LIBDIR})
set_target_properties(pamctl_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_rel_lib}")
install(TARGETS pamctl_python LIBRARY DESTINATION ${PAMCTL_PYTHON_INSTALL_DIR}/pamctl)
install(FILES ${_py_files} DESTINATION ${PAMCTL_PYTHON_INSTALL_DIR}/pamctl)
