# Benchmarks of the core component (built only with `cmake --preset bench`, run on demand).
add_executable(bench_rig_log bench_rig_log.cpp)
target_link_libraries(bench_rig_log PRIVATE pamctl_core benchmark::benchmark)
pamctl_configure_target(bench_rig_log)
