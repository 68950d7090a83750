pamctl_add_test(test_sim SOURCES test_simulator.cpp test_protocols.cpp LIBS pamctl_core)
