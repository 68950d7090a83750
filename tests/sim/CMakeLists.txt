pamctl_add_test(test_sim SOURCES test_simulator.cpp test_phenomena.cpp test_protocols.cpp test_joint.cpp
  test_calibration.cpp LIBS pamctl_sim)
pamctl_add_test(test_simulate_cli SOURCES test_simulate_cli.cpp LIBS pamctl_sim)
add_dependencies(test_simulate_cli pamctl_tool)
