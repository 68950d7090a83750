# NN engine benchmarks (Google Benchmark; `cmake --preset bench`, run on demand, never in CI).
# torch_baseline.py runs the same models in Debian's python3-torch as the named baseline.
add_executable(bench_nn bench_nn.cpp)
target_link_libraries(bench_nn PRIVATE pamctl_estimators benchmark::benchmark Threads::Threads)
pamctl_configure_target(bench_nn)
