# Controller benchmarks (bench preset only; run on demand, never in CI): docs/controllers.md.
#   bench_mpc  -- MPC solve time, N = 20, nonlinear identified model: warm (the controller's
#                 normal tick) and cold (first solve), condensed and full programs in the same
#                 run, the loop-rate MPC (100 Hz, N = 200, blocked moves), plus PID as the floor.
add_executable(bench_mpc bench_mpc.cpp)
target_link_libraries(bench_mpc PRIVATE pamctl_controllers pamctl_sim benchmark::benchmark)
pamctl_configure_target(bench_mpc)
