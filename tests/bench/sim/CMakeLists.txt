# Benchmarks of the rig simulator (built only with `cmake --preset bench`, run on demand).
add_executable(bench_simulator bench_simulator.cpp)
target_link_libraries(bench_simulator PRIVATE pamctl_sim benchmark::benchmark)
pamctl_configure_target(bench_simulator)
