// `pamctl node rig` and `pamctl node control` as separate processes on Fast DDS over
// 127.0.0.1: the loop runs, kill -9 of either node is detected on time by the other, both
// recover when the peer returns, SIGINT exits cleanly with a complete log, and nothing is left
// in /dev/shm.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>

#include <pamctl/file_io.hpp>
#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/transport.hpp>

#include "child_process.hpp"

namespace pt = pamctl::transport;
using namespace std::chrono_literals;
using pamctl::test::ChildProcess;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kDomainKillControl = 64;
constexpr int kDomainKillRig = 65;
constexpr int kDomainLog = 66;
constexpr int kDomainTwoMuscles = 160;
constexpr double kRateHz = 10.0;
constexpr auto kPeriod = std::chrono::milliseconds(100);

std::vector<std::string> rig_cmd(int domain, double duration_s = 0.0) {
  return {PAMCTL_TOOL_PATH,
          "node",
          "rig",
          "--domain",
          std::to_string(domain),
          "--rate-hz",
          "10",
          "--transport",
          "loopback",
          "--load-n",
          "1.2",
          "--seed",
          "3",
          "--duration-s",
          std::to_string(duration_s)};
}

std::vector<std::string> control_cmd(int domain, const std::string& log = {}) {
  std::vector<std::string> c = {PAMCTL_TOOL_PATH,
                                "node",
                                "control",
                                "--domain",
                                std::to_string(domain),
                                "--rate-hz",
                                "10",
                                "--transport",
                                "loopback",
                                "--estimator",
                                "truth",
                                "--controller",
                                "constant",
                                "--command-kpa",
                                "150",
                                "--reference-mm",
                                "90"};
  if (!log.empty()) {
    c.push_back("--log");
    c.push_back(log);
  }
  return c;
}

// An observer participant: sees the rig's samples, so that a test can kill a node in the
// middle of a period rather than at an arbitrary phase.
struct Observer {
  explicit Observer(int domain) {
    pt::TransportOptions o;
    o.rate_hz = kRateHz;
    pt::FastDdsOptions d;
    d.domain_id = domain;
    d.profile = pt::DdsProfile::kLoopback;
    d.participant_name = "test_observer";
    transport = pt::make_fastdds_transport(o, d);
    sensor = transport->subscription<pt::SensorSample>();
  }
  // Waits for the next sample, then half a period.
  bool wait_mid_period() {
    pt::SensorSample s;
    while (sensor->take(s)) {
    }
    const auto end = Clock::now() + 3s;
    while (!sensor->wait(100ms))  // wakes early on peer events too
      if (Clock::now() > end) return false;
    std::this_thread::sleep_for(kPeriod / 2);
    return true;
  }
  std::unique_ptr<pt::Transport> transport;
  std::unique_ptr<pt::Subscription<pt::SensorSample>> sensor;
};

double periods(Clock::duration d) {
  return std::chrono::duration<double>(d).count() / std::chrono::duration<double>(kPeriod).count();
}

}  // namespace

TEST(NodesOverFastDds, RigVentsWithinThreePeriodsOfAKilledControllerAndResumes) {
  const auto shm_before = pamctl::test::fastdds_shm_files();
  Observer observer(kDomainKillControl);
  ChildProcess rig(rig_cmd(kDomainKillControl));
  auto control = std::make_unique<ChildProcess>(control_cmd(kDomainKillControl));
  ASSERT_TRUE(rig.wait_line("rig: rig_running", 15s)) << rig.output() << control->output();
  std::this_thread::sleep_for(500ms);  // a few periods of steady control
  ASSERT_TRUE(observer.wait_mid_period());
  const auto killed = Clock::now();
  control->signal(SIGKILL);
  const auto vented = rig.wait_line("rig: rig_vented", 5s, killed);
  ASSERT_TRUE(vented) << rig.output();
  const double p = periods(vented->time - killed);
  std::printf("rig vented %.2f periods after kill -9 of the controller: %s\n", p,
              vented->text.c_str());
  EXPECT_LE(p, 3.0) << vented->text;
  EXPECT_GE(p, 1.0) << "vented before the deadline could have passed: " << vented->text;
  EXPECT_EQ(control->wait_exit(5s), 128 + SIGKILL);

  const auto restarted = Clock::now();
  control = std::make_unique<ChildProcess>(control_cmd(kDomainKillControl));
  EXPECT_TRUE(rig.wait_line("rig: rig_running", 15s, restarted)) << rig.output();

  control->signal(SIGINT);
  rig.signal(SIGINT);
  EXPECT_EQ(control->wait_exit(10s), 0) << control->output();
  EXPECT_EQ(rig.wait_exit(10s), 0) << rig.output();
  EXPECT_TRUE(rig.wait_line("rig: rig_stopped", 1s));
  EXPECT_EQ(pamctl::test::fastdds_shm_files(), shm_before);
}

TEST(NodesOverFastDds, ControllerReportsSensorLossWithinTwoPeriodsOfAKilledRigAndResumes) {
  const auto shm_before = pamctl::test::fastdds_shm_files();
  Observer observer(kDomainKillRig);
  ChildProcess control(control_cmd(kDomainKillRig));
  auto rig = std::make_unique<ChildProcess>(rig_cmd(kDomainKillRig));
  ASSERT_TRUE(control.wait_line("control: control_running", 15s))
      << control.output() << rig->output();
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(observer.wait_mid_period());
  const auto killed = Clock::now();
  rig->signal(SIGKILL);
  const auto lost = control.wait_line("control: control_sensor_lost", 5s, killed);
  ASSERT_TRUE(lost) << control.output();
  const double p = periods(lost->time - killed);
  std::printf("controller reported sensor loss %.2f periods after kill -9 of the rig\n", p);
  EXPECT_LE(p, 2.0) << lost->text;
  EXPECT_EQ(rig->wait_exit(5s), 128 + SIGKILL);

  const auto restarted = Clock::now();
  rig = std::make_unique<ChildProcess>(rig_cmd(kDomainKillRig));
  EXPECT_TRUE(control.wait_line("resumed", 15s, restarted)) << control.output();
  EXPECT_TRUE(rig->wait_line("rig: rig_running", 5s, restarted)) << rig->output();

  rig->signal(SIGTERM);
  control.signal(SIGTERM);
  EXPECT_EQ(rig->wait_exit(10s), 0) << rig->output();
  EXPECT_EQ(control.wait_exit(10s), 0) << control.output();
  EXPECT_EQ(pamctl::test::fastdds_shm_files(), shm_before);
}

TEST(NodesOverFastDds, ControlLogIsFlushedWhileRunningAndCompleteAfterSigint) {
  const std::string log = ::testing::TempDir() + "pamctl_node_control_log.csv";
  std::remove(log.c_str());
  ChildProcess rig(rig_cmd(kDomainLog));
  ChildProcess control(control_cmd(kDomainLog, log));
  ASSERT_TRUE(control.wait_line("control: control_running", 15s)) << control.output();
  std::this_thread::sleep_for(1500ms);
  // While the node runs its log grows beside its path (pamctl::partial_path), and takes the
  // path when the node stops.
  auto count_rows = [&](const std::string& path) {
    std::ifstream in(path);
    std::string line;
    int rows = 0;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#' && line.rfind("time_s", 0) != 0) ++rows;
    return rows;
  };
  const int rows_running = count_rows(pamctl::partial_path(log));
  EXPECT_GE(rows_running, 8) << "less than 1 s of rows on disk after 1.5 s of control";
  // Interrupt just after a sample, well inside the 0.2 s flush interval: its row is only on
  // disk if stopping drains the log.
  Observer observer(kDomainLog);
  ASSERT_TRUE(observer.wait_mid_period());
  control.signal(SIGINT);
  ASSERT_EQ(control.wait_exit(10s), 0) << control.output();
  const auto summary = control.wait_line("control: summary: samples=", 1s);
  ASSERT_TRUE(summary) << control.output();
  const int samples = std::stoi(summary->text.substr(summary->text.find("samples=") + 8));
  EXPECT_EQ(count_rows(log), samples) << "every sample handled is in the log";
  EXPECT_FALSE(std::ifstream(pamctl::partial_path(log)).good()) << "the partial log was left";
  rig.signal(SIGINT);
  EXPECT_EQ(rig.wait_exit(10s), 0);
  std::remove(log.c_str());
}

// One rig process and one control process hosting two muscles each (a joint's pair on one
// participant per process, one thread per muscle): each muscle runs on its own controller's
// command, both logs are complete after SIGINT. The TSan stage runs it (NodesOverFastDds.*):
// the per-muscle threads of both node kinds under ThreadSanitizer.
TEST(NodesOverFastDds, TwoMusclesPerProcessEachRunOnTheirOwnCommand) {
  const std::string base = ::testing::TempDir() + "pamctl_two_muscles_";
  const std::string flexor_log = base + "j1-flexor.csv", extensor_log = base + "j1-extensor.csv";
  std::remove(flexor_log.c_str());
  std::remove(extensor_log.c_str());
  std::vector<std::string> rig = rig_cmd(kDomainTwoMuscles);
  for (const char* a : {"--rig", "j1/flexor", "--rig", "j1/extensor"}) rig.emplace_back(a);
  std::vector<std::string> control = control_cmd(kDomainTwoMuscles, base + "{rig}.csv");
  for (std::size_t i = 0; i + 1 < control.size(); ++i)
    if (control[i] == "--command-kpa") control[i + 1] = "60";
  for (const char* a : {"--command-kpa", "200", "--rig", "j1/flexor", "--rig", "j1/extensor"})
    control.emplace_back(a);
  ChildProcess rigs(rig);
  ChildProcess controls(control);
  ASSERT_TRUE(controls.wait_line("control_running", 20s)) << controls.output();
  std::this_thread::sleep_for(3s);  // both pressures settle on their commands
  controls.signal(SIGINT);
  ASSERT_EQ(controls.wait_exit(10s), 0) << controls.output();
  rigs.signal(SIGINT);
  ASSERT_EQ(rigs.wait_exit(10s), 0) << rigs.output();
  for (const char* muscle : {"j1/flexor", "j1/extensor"})
    EXPECT_TRUE(controls.wait_line(std::string("rig=") + muscle, 1s)) << controls.output();
  // The last rows of each log: the muscle's pressure near its own command.
  auto last_pressure = [](const std::string& path) {
    std::ifstream in(path);
    std::string line, header, last;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (header.empty())
        header = line;
      else
        last = line;
    }
    std::size_t column = 0, at = 0;
    for (std::size_t next; (next = header.find(',', at)) != std::string::npos; at = next + 1) {
      if (header.compare(at, next - at, "pressure_kpa") == 0) break;
      ++column;
    }
    std::size_t field = 0, pos = 0;
    for (; field < column && pos != std::string::npos; ++field) {
      pos = last.find(',', pos);
      if (pos != std::string::npos) ++pos;
    }
    return pos == std::string::npos ? std::nan("") : std::stod(last.substr(pos));
  };
  EXPECT_NEAR(last_pressure(flexor_log), 60.0, 10.0) << flexor_log;
  EXPECT_NEAR(last_pressure(extensor_log), 200.0, 10.0) << extensor_log;
  std::remove(flexor_log.c_str());
  std::remove(extensor_log.c_str());
}

TEST(NodesOverFastDds, BadOptionsExitTwoNamingTheOption) {
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"rig", "--rate-hz", "0"}, "TransportOptions.rate_hz"},
      {{"rig", "--transport", "shm"}, "--transport"},
      {{"rig", "--rig", "a//b"}, "TransportOptions.rig"},
      {{"rig", "--rig", "a/b", "--rig", "a/b"}, "given twice"},
      {{"rig", "--rig", "a/b", "--rig", "a/c", "--load-n", "1", "--load-n", "2", "--load-n", "3"},
       "--load-n"},
      {{"control", "--rig", "a/b", "--rig", "a/c", "--estimator", "truth", "--controller", "mpc"},
       "--controller mpc"},
      {{"control", "--rig", "a/b", "--rig", "a/c", "--estimator", "truth", "--controller",
        "constant", "--command-kpa", "10", "--log", "x.csv"},
       "{rig}"},
      {{"rig", "--domain", "300"}, "FastDdsOptions.domain_id"},
      {{"control", "--estimator", "truth", "--controller", "bang"}, "--controller"},
      {{"control", "--estimator", "/nonexistent/model.json", "--controller", "pid"},
       "/nonexistent/model.json"},
      {{"control", "--estimator", "truth", "--controller", "pid", "--reference", "triangle",
        "--reference-mm", "90"},
       "exclude each other"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv = {PAMCTL_TOOL_PATH, "node"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    ChildProcess p(argv);
    EXPECT_EQ(p.wait_exit(10s), 2) << c.expected << "\n" << p.output();
    EXPECT_TRUE(p.wait_line(c.expected, 2s)) << p.output();
  }
}
