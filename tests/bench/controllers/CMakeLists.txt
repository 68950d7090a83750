# Controller benchmarks (bench preset only; run on demand, never in CI): docs/controllers.md.
#   bench_mpc  -- MPC solve time, N = 20, nonlinear identified model: warm (the controller's
#                 normal tick) and cold (first solve) in the same run, plus PID as the floor.
add_executable(bench_mpc bench_mpc.cpp)
target_link_libraries(bench_mpc PRIVATE pamctl_controllers pamctl_sim benchmark::benchmark)
pamctl_configure_target(bench_mpc)
