# The loop component: the closed loop on the simulator.
pamctl_add_test(test_loop SOURCES test_closed_loop.cpp
                LIBS pamctl_loop pamctl_controllers pamctl_estimators pamctl_sim)
pamctl_add_test(test_pid_tuning SOURCES test_pid_tuning.cpp
                LIBS pamctl_loop pamctl_controllers pamctl_estimators)
pamctl_add_test(test_joint_loop SOURCES test_joint_loop.cpp
                LIBS pamctl_loop pamctl_controllers pamctl_estimators pamctl_sim)
