# Smoke tests: every example runs (short) and exits 0.
if(TARGET example_pid_length_tracking)
  add_test(NAME example_pid_length_tracking
           COMMAND $<TARGET_FILE:example_pid_length_tracking> truth 20)
  add_test(NAME example_mpc_length_tracking
           COMMAND $<TARGET_FILE:example_mpc_length_tracking> truth 10)
  add_test(NAME example_estimator_comparison
           COMMAND $<TARGET_FILE:example_estimator_comparison> --duration-s 5 --controllers pid)
  add_test(NAME example_antagonistic_joint
           COMMAND $<TARGET_FILE:example_antagonistic_joint> 10 1.9)
  set_tests_properties(example_pid_length_tracking example_mpc_length_tracking
                       example_estimator_comparison example_antagonistic_joint PROPERTIES TIMEOUT 120)
  set_tests_properties(example_antagonistic_joint PROPERTIES
                       PASS_REGULAR_EXPRESSION "linear +[0-9.]+ +[0-9.]+")
  set_tests_properties(example_estimator_comparison PROPERTIES
                       PASS_REGULAR_EXPRESSION "pid +linear +smooth-random")
endif()
