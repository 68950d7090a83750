// Reading a 1 million-row rig log: pamctl's reader against a naive std::getline + std::stod
// reader and against only reading the bytes, in the same run. Prints the ratios at the end.
//
//   cmake --preset bench && cmake --build --preset bench --target bench_rig_log
//   ./build/bench/tests/bench/core/bench_rig_log
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/rig_log.hpp>

namespace {

constexpr std::size_t kRows = 1000000;

/// A simulator-like log (full-precision doubles, 10 runs, a pattern label), written once by
/// pamctl's writer to a scratch file.
const std::string& log_path() {
  static const std::string path = [] {
    pamctl::Dataset d;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const char* patterns[] = {"step", "triangle", "random"};
    for (std::size_t i = 0; i < kRows; ++i) {
      pamctl::Sample s;
      s.time_s = 0.1 * static_cast<double>(i % 100000);
      s.command_kpa = 300.0 * u(rng);
      s.pressure_kpa = s.command_kpa + u(rng) - 0.5;
      s.fiber = 1.0 - 0.2 * u(rng);
      s.load_n = 1.2 + 0.5 * static_cast<double>(i / 100000 % 3);
      s.length_mm = 100.0 - 17.0 * u(rng);
      d.append(s, static_cast<std::int64_t>(i / 100000), patterns[i / 100000 % 3]);
    }
    const std::string p = "/tmp/pamctl_bench_rig_log_" + std::to_string(::getpid()) + ".csv";
    pamctl::write_rig_log(p, d);
    return p;
  }();
  return path;
}

/// The file's bytes, read the fastest simple way: one fread into a buffer of the file's size.
std::string read_bytes(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  std::fseek(f, 0, SEEK_END);
  std::string text(static_cast<std::size_t>(std::ftell(f)), '\0');
  std::fseek(f, 0, SEEK_SET);
  text.resize(std::fread(text.data(), 1, text.size(), f));
  std::fclose(f);
  return text;
}

void BM_PamctlReadRigLog(benchmark::State& state) {
  for (auto _ : state) {
    pamctl::Dataset d = pamctl::read_rig_log(log_path());
    benchmark::DoNotOptimize(d.numeric("fiber").data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kRows));
}

void BM_PamctlParseInMemory(benchmark::State& state) {
  const std::string text = read_bytes(log_path());
  for (auto _ : state) {
    pamctl::Dataset d = pamctl::parse_rig_log(text, "bench");
    benchmark::DoNotOptimize(d.numeric("fiber").data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kRows));
}

/// The baseline: what a first CSV reader looks like (getline per line and per field, stod),
/// without any of the format's checks.
void BM_BaselineGetlineStod(benchmark::State& state) {
  for (auto _ : state) {
    std::ifstream in(log_path());
    std::string line, field;
    std::vector<std::string> header;
    std::vector<std::vector<double>> num;
    std::vector<std::string> pattern;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::stringstream ss(line);
      if (header.empty()) {
        while (std::getline(ss, field, ',')) header.push_back(field);
        num.resize(header.size());
        continue;
      }
      for (std::size_t j = 0; std::getline(ss, field, ','); ++j) {
        if (header[j] == "pattern")
          pattern.push_back(field);
        else
          num[j].push_back(field.empty() ? 0.0 : std::stod(field));
      }
    }
    benchmark::DoNotOptimize(num.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kRows));
}

/// The floor: only reading the file's bytes into memory.
void BM_BaselineReadBytes(benchmark::State& state) {
  for (auto _ : state) {
    std::string text = read_bytes(log_path());
    benchmark::DoNotOptimize(text.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kRows));
}

BENCHMARK(BM_PamctlReadRigLog)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PamctlParseInMemory)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_BaselineGetlineStod)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_BaselineReadBytes)->Unit(benchmark::kMillisecond)->MinTime(2.0);

/// Console output plus the mean time per benchmark, for the ratios printed at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Iteration)
        times_[r.benchmark_name()] = {r.GetAdjustedRealTime(), r.GetAdjustedCPUTime()};
    ConsoleReporter::ReportRuns(runs);
  }
  /// Ratios on wall time and on CPU time (the CPU time is the steadier figure on a shared
  /// machine).
  void print_ratios() const {
    const auto get = [&](const char* n) {
      const auto it = times_.find(std::string(n) + "/min_time:2.000");
      return it == times_.end() ? std::pair<double, double>{0.0, 0.0} : it->second;
    };
    const auto read = get("BM_PamctlReadRigLog");
    const auto parse = get("BM_PamctlParseInMemory");
    const auto naive = get("BM_BaselineGetlineStod");
    const auto bytes = get("BM_BaselineReadBytes");
    if (read.first <= 0.0 || naive.first <= 0.0 || bytes.first <= 0.0) return;
    std::printf(
        "\n1M rows (wall / CPU): read_rig_log %.0f / %.0f ms, parse_rig_log in memory "
        "%.0f / %.0f ms\n",
        read.first, read.second, parse.first, parse.second);
    std::printf("baseline getline+stod %.0f / %.0f ms: read_rig_log is %.1fx / %.1fx faster\n",
                naive.first, naive.second, naive.first / read.first, naive.second / read.second);
    std::printf("reading the bytes only %.0f / %.0f ms: read_rig_log costs %.1fx / %.1fx that\n",
                bytes.first, bytes.second, read.first / bytes.first, read.second / bytes.second);
  }

 private:
  std::map<std::string, std::pair<double, double>> times_;  // wall, CPU (ms)
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::printf("writing the 1M-row log %s\n", log_path().c_str());  // before any timing
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  std::remove(log_path().c_str());
  benchmark::Shutdown();
  return 0;
}
