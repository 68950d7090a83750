pamctl_add_test(test_estimators
  SOURCES test_estimator_suite.cpp test_linear.cpp test_neural.cpp test_sensor_checks.cpp
          test_sample_rate.cpp test_fine_tune.cpp
          alloc_counter.cpp
  LIBS pamctl_estimators pamctl_sim nlohmann_json::nlohmann_json)
pamctl_add_test(test_tool_estimators
  SOURCES test_tool_estimators.cpp
  LIBS pamctl_estimators nlohmann_json::nlohmann_json)
add_dependencies(test_tool_estimators pamctl_tool)

# Importers: numpy only (Debian's /usr/bin/python3 with python3-numpy); the golden files were
# made by tests/golden/make_convert_golden.py with python3-torch, which CI does not need.
if(EXISTS /usr/bin/python3)
  pamctl_add_test(test_convert SOURCES test_convert.cpp
                  LIBS pamctl_estimators nlohmann_json::nlohmann_json)
  target_compile_definitions(test_convert PRIVATE PAMCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME convert_py COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_convert.py)
  set_tests_properties(convert_py PROPERTIES TIMEOUT 120)
endif()
pamctl_add_test(test_train_sigint
  SOURCES test_train_sigint.cpp
  LIBS pamctl_estimators nlohmann_json::nlohmann_json)
add_dependencies(test_train_sigint pamctl_tool)
