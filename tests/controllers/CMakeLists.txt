pamctl_add_test(test_controllers
  SOURCES test_safety.cpp test_reference.cpp test_pid.cpp test_plant_model.cpp
          test_controller_suite.cpp test_mpc.cpp test_mpc_condensed.cpp test_plant_provenance.cpp
          test_plant_file.cpp
  LIBS pamctl_loop pamctl_controllers pamctl_estimators pamctl_sim nlohmann_json::nlohmann_json)
# test_mpc.cpp checks the MPC's internal nonlinear program (controllers/src/mpc_problem.hpp,
# Ipopt-free) by finite differences.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(test_mpc.cpp test_mpc_condensed.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
