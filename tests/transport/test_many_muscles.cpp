// Many rigs on one DDS domain (issue 21): 16 muscles, 8 joints x flexor/extensor, named
// arm/j<k>/<flexor|extensor>, hosted by 4 `pamctl node rig` processes (one per two joints) and
// commanded by 4 `pamctl node control` processes grouped the other way (muscle i by process
// i % 4), so that every control process talks to every rig process. Each controller commands
// its own constant pressure; every muscle must end at its own pressure (no cross-talk), every
// log must have every seq (no lost sample), and a control process killed with -9 must vent its
// muscles only: the other twelve stay commanded to the end. Correctness only, no timing: the
// test runs on a loaded 2-core machine.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <pamctl/file_io.hpp>

#include "child_process.hpp"

using namespace std::chrono_literals;
using pamctl::test::ChildProcess;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kDomain = 140;
constexpr int kMuscles = 16;
constexpr int kProcesses = 4;  // of each kind
constexpr int kKilled = 3;     // the control process killed with -9

std::string muscle(int i) {
  return "arm/j" + std::to_string(i / 2) + (i % 2 == 0 ? "/flexor" : "/extensor");
}
// Muscle i's own pressure: 16 distinct values, 10 kPa apart.
double pressure_of(int i) { return 40.0 + 10.0 * i; }
int rig_process_of(int i) { return i / (kMuscles / kProcesses); }
int control_process_of(int i) { return i % kProcesses; }

std::string log_of(const std::string& dir, int i) {
  std::string name = muscle(i);
  std::replace(name.begin(), name.end(), '/', '-');
  return dir + "log_" + name + ".csv";
}

std::vector<std::string> rig_cmd(int p) {
  std::vector<std::string> rigs;
  for (int i = 0; i < kMuscles; ++i)
    if (rig_process_of(i) == p) rigs.push_back(muscle(i));
  return pamctl::test::node_argv("rig", kDomain, "50", {"--seed", std::to_string(100 * (p + 1))},
                                 rigs);
}

std::vector<std::string> control_cmd(int p, const std::string& dir) {
  std::vector<std::string> extra = {
      "--estimator",    "truth", "--controller", "constant",
      "--reference-mm", "90",    "--log",        dir + "log_{rig}.csv"};
  std::vector<std::string> rigs;
  for (int i = 0; i < kMuscles; ++i)
    if (control_process_of(i) == p) {
      rigs.push_back(muscle(i));
      extra.push_back("--command-kpa");
      extra.push_back(std::to_string(pressure_of(i)));
    }
  return pamctl::test::node_argv("control", kDomain, "50", extra, rigs);
}

// The rows of a control node's log: column -> values.
std::map<std::string, std::vector<double>> read_log(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string field;
    std::vector<std::string> fields;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    if (header.empty()) {
      header = fields;
      continue;
    }
    for (std::size_t k = 0; k < header.size(); ++k) {
      // numbers; an empty field (not measured) or a quoted status is NaN
      char* end = nullptr;
      const double v = k < fields.size() ? std::strtod(fields[k].c_str(), &end) : 0.0;
      const bool number = k < fields.size() && !fields[k].empty() && *end == '\0';
      columns[header[k]].push_back(number ? v : std::nan(""));
    }
  }
  return columns;
}

// The value of `key=` on the summary line of `rig` in a node's output, or -1.
double summary_field(const std::string& output, const std::string& kind, const std::string& rig,
                     const std::string& key) {
  std::stringstream ss(output);
  std::string line;
  while (std::getline(ss, line)) {
    if (line.rfind(kind + ": summary:", 0) != 0) continue;
    if (line.size() < rig.size() + 4 ||
        line.compare(line.size() - rig.size() - 4, std::string::npos, "rig=" + rig) != 0)
      continue;
    const std::size_t at = line.find(" " + key + "=");
    if (at == std::string::npos) return -1;
    return std::stod(line.substr(at + key.size() + 2));
  }
  return -1;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::nan("") : v[v.size() / 2];
}

}  // namespace

TEST(ManyMuscles, SixteenMusclesOnOneDomainEachFollowItsOwnControllerAndOutliveAKilledOne) {
  const auto shm_before = pamctl::test::fastdds_shm_files();
  const std::string dir = ::testing::TempDir() + "pamctl_many_muscles_";
  for (int i = 0; i < kMuscles; ++i) {
    std::remove(log_of(dir, i).c_str());
    std::remove(pamctl::partial_path(log_of(dir, i)).c_str());
  }
  std::vector<std::unique_ptr<ChildProcess>> controls, rigs;
  for (int p = 0; p < kProcesses; ++p)
    controls.push_back(std::make_unique<ChildProcess>(control_cmd(p, dir)));
  for (int p = 0; p < kProcesses; ++p) rigs.push_back(std::make_unique<ChildProcess>(rig_cmd(p)));
  auto all_output = [&] {
    std::string s;
    for (auto& c : controls) s += c->output();
    for (auto& r : rigs) s += r->output();
    return s;
  };
  // Every muscle commanded.
  for (int i = 0; i < kMuscles; ++i)
    ASSERT_TRUE(rigs[rig_process_of(i)]->wait_line("rig: rig_running: rig " + muscle(i) + ":", 30s))
        << muscle(i) << "\n"
        << all_output();
  std::this_thread::sleep_for(3s);  // the regulators reach their pressures
  const auto killed = Clock::now();
  controls[kKilled]->signal(SIGKILL);
  EXPECT_EQ(controls[kKilled]->wait_exit(5s), 128 + SIGKILL);
  // The killed process's muscles vent and stay vented; the others keep running.
  for (int i = 0; i < kMuscles; ++i) {
    if (control_process_of(i) != kKilled) continue;
    EXPECT_TRUE(
        rigs[rig_process_of(i)]->wait_line("rig: rig_vented: rig " + muscle(i) + ":", 10s, killed))
        << muscle(i) << "\n"
        << rigs[rig_process_of(i)]->output();
  }
  std::this_thread::sleep_for(2s);
  for (auto& r : rigs) r->signal(SIGINT);
  for (auto& r : rigs) EXPECT_EQ(r->wait_exit(15s), 0) << r->output();
  for (int p = 0; p < kProcesses; ++p)
    if (p != kKilled) controls[p]->signal(SIGINT);
  for (int p = 0; p < kProcesses; ++p) {
    if (p != kKilled) {
      EXPECT_EQ(controls[p]->wait_exit(15s), 0) << controls[p]->output();
    }
  }
  for (auto& c : controls) c->wait_eof(5s);
  for (auto& r : rigs) r->wait_eof(5s);

  for (int i = 0; i < kMuscles; ++i) {
    const std::string name = muscle(i);
    const std::string rig_out = rigs[rig_process_of(i)]->output();
    SCOPED_TRACE(name);
    EXPECT_GT(summary_field(rig_out, "rig", name, "commands"), 0) << rig_out;
    if (control_process_of(i) == kKilled) {
      // vented after the kill and never running again
      const auto again =
          rigs[rig_process_of(i)]->wait_line("rig: rig_running: rig " + name + ":", 0ms, killed);
      EXPECT_FALSE(again) << again->text;
      continue;
    }
    const std::string ctl_out = controls[control_process_of(i)]->output();
    EXPECT_EQ(summary_field(ctl_out, "control", name, "lost"), 0) << ctl_out;
    const auto log = read_log(log_of(dir, i));
    const auto& seq = log.at("seq");
    const auto& command = log.at("command_kpa");
    const auto& pressure = log.at("pressure_kpa");
    const auto& commanded = log.at("commanded");
    ASSERT_GE(seq.size(), 150U) << log_of(dir, i);
    EXPECT_EQ(static_cast<double>(seq.size()), summary_field(ctl_out, "control", name, "samples"));
    // no lost sample: every seq from the first one on
    for (std::size_t k = 1; k < seq.size(); ++k)
      ASSERT_EQ(seq[k], seq[k - 1] + 1) << "row " << k << " of " << log_of(dir, i);
    // its own command only (ramped up by the rate limit), and its own pressure at the end,
    // two seconds after the other controller was killed
    for (std::size_t k = 0; k < command.size(); ++k) {
      if (commanded[k] == 1.0) {
        ASSERT_LE(command[k], pressure_of(i) + 1e-9) << "row " << k;
      }
    }
    // (medians of the last second: a moment's loss under load ramps the command up again)
    const std::ptrdiff_t tail = 50;
    EXPECT_EQ(median({command.end() - tail, command.end()}), pressure_of(i));
    EXPECT_NEAR(median({pressure.end() - tail, pressure.end()}), pressure_of(i), 3.0);
    std::remove(log_of(dir, i).c_str());
  }
  for (int i = 0; i < kMuscles; ++i) std::remove(pamctl::partial_path(log_of(dir, i)).c_str());
  EXPECT_EQ(pamctl::test::fastdds_shm_files(), shm_before);
}
