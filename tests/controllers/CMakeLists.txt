pamctl_add_test(test_controllers
  SOURCES test_safety.cpp test_reference.cpp test_pid.cpp test_plant_model.cpp
          test_controller_suite.cpp test_closed_loop.cpp
  LIBS pamctl_controllers pamctl_estimators pamctl_core)
