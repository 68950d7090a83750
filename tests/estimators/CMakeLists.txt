pamctl_add_test(test_estimators
  SOURCES test_estimator_suite.cpp test_linear.cpp alloc_counter.cpp
  LIBS pamctl_estimators nlohmann_json::nlohmann_json)
pamctl_add_test(test_tool_estimators
  SOURCES test_tool_estimators.cpp
  LIBS pamctl_estimators nlohmann_json::nlohmann_json)
add_dependencies(test_tool_estimators pamctl_tool)
