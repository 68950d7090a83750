# Examples: each builds in CI and runs in a smoke test (tests/examples).
foreach(example pid_length_tracking mpc_length_tracking estimator_comparison antagonistic_joint)
  add_executable(example_${example} ${example}.cpp)
  target_link_libraries(example_${example} PRIVATE pamctl::pamctl)
  set_target_properties(example_${example} PROPERTIES OUTPUT_NAME ${example}
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/examples)
  pamctl_configure_target(example_${example})
endforeach()
