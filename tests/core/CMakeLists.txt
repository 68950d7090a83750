pamctl_add_test(test_core SOURCES test_dataset.cpp LIBS pamctl_core)
