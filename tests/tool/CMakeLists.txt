# Every settings struct's validate() on out-of-range and contradictory values.
pamctl_add_test(test_options_errors SOURCES test_options_errors.cpp
                LIBS pamctl_controllers pamctl_estimators pamctl_transport pamctl_core)
