# The core component: data types, rig-log I/O and the rig simulator. Each folder lists its own
# sources in sources.cmake.
set(PAMCTL_CORE_SOURCES)
include(core/sources.cmake)
include(sim/sources.cmake)
include(board/sources.cmake)
pamctl_add_library(pamctl_core core SOURCES ${PAMCTL_CORE_SOURCES})
target_include_directories(pamctl_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_core PUBLIC Eigen3::Eigen)
# JSON of the provenance object (model and plant files); private: no public header needs it.
target_link_libraries(pamctl_core PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(pamctl_core PUBLIC cxx_std_17)
# include/pamctl/loop/ belongs to pamctl_loop, which installs it.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/pamctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN loop EXCLUDE)
