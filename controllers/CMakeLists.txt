# The controllers component: PID, MPC (Ipopt, private behind a pimpl), the safety policy,
# reference sources and the identified plant model (the closed loop is in src/loop).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

pamctl_add_library(pamctl_controllers controllers SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mpc.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mpc_condensed.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mpc_problem.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mpc_program.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/alignment.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/hysteresis_fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/identify.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/length_fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/nnls.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/regulator_fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/runs.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/joint_pid.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/pid.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/plant_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/plant_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/reference.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/safety.cpp
)
# Ipopt's task clocks without a system call each (controllers/src/ipopt_clock.cpp says what
# changes for other Ipopt users in the process).
option(PAMCTL_IPOPT_STEADY_CLOCK "Ipopt's CpuTime/SysTime on a steady clock (no getrusage)" ON)
if(PAMCTL_IPOPT_STEADY_CLOCK)
  target_sources(pamctl_controllers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/ipopt_clock.cpp)
endif()
target_include_directories(pamctl_controllers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Ipopt is private: no public header includes it (MpcController is a pimpl).
target_link_libraries(pamctl_controllers PUBLIC pamctl_estimators
                                         PRIVATE PkgConfig::IPOPT nlohmann_json::nlohmann_json
                                                 $<BUILD_INTERFACE:pamctl_internal>)
install(DIRECTORY include/pamctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# GCC 12 reports a false -Wmaybe-uninitialized inside its AVX-512 intrinsics when Eigen's
# dense solvers are inlined with -march=native (a GCC bug; the location is in the compiler's
# own header, so a pragma in our file cannot silence it).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/identify/hysteresis_fit.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/length_fit.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/nnls.cpp
    PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
