# The core component (pamctl::core): samples, datasets, the rig-log format, the Plant interface,
# names, errors, provenance and safe file output. Everything else builds on it; it includes no
# other component. Its public headers are the files directly in include/pamctl/.
pamctl_add_library(pamctl_core core SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/error.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/names.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dataset.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/plant.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/provenance.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rig_log.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/file_io.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/command_timing.cpp
)
target_include_directories(pamctl_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_core PUBLIC Eigen3::Eigen)
# JSON of the provenance object (model and plant files); private: no public header needs it.
target_link_libraries(pamctl_core PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(pamctl_core PUBLIC cxx_std_17)
# Eigen's heap alignment is part of our ABI: a matrix allocated in the library (built with
# -march=native: AVX-512 gives 64-byte aligned blocks from Eigen's own allocator) and freed in a
# consumer built for plain x86-64 (16 bytes: plain free()) corrupts the heap. The bound is
# published with the target, so every unit that uses pamctl agrees on it, whatever its -march.
target_compile_definitions(pamctl_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64)
# Only the core's own headers: the subfolders belong to the other components.
pamctl_install_headers(pamctl_core FILES
  command_timing.hpp dataset.hpp error.hpp fields.hpp file_io.hpp joint_plant.hpp names.hpp plant.hpp provenance.hpp rig_log.hpp
  sample.hpp status.hpp)

# Internal headers the components share (src/core/internal/): not installed and not part of the
# API. Linked as $<BUILD_INTERFACE:pamctl_internal> so that no export names it.
add_library(pamctl_internal INTERFACE)
target_include_directories(pamctl_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
target_link_libraries(pamctl_internal INTERFACE pamctl_core nlohmann_json::nlohmann_json)
