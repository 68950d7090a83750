// SIGINT and SIGTERM at any moment (docs/errors.md, "Stopping pamctl"):
// - `pamctl track` keeps no handler: the signal ends it (exit status 128 + signal in a shell),
//   and its log, written once at the end through write_file_atomically(), is then either the
//   previous file untouched or the complete new log; never a partial or temporary file.
// - `pamctl node rig` / `pamctl node control` stop cleanly on either signal (vent, drain the
//   log, delete the participant) and exit 0; a signal that arrives before the handler is
//   installed (the first milliseconds) ends the process before any log is opened.
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <pamctl/rig_log.hpp>

#include "../transport/child_process.hpp"
#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

using namespace std::chrono_literals;

class Signals : public ToolTest {};

// 12 moments from the start (before main) to well past the end of a run (which takes as long
// as the first, unsignalled run); each run is checked.
TEST_F(Signals, TrackStoppedAtAnyMomentLeavesTheOldLogOrTheCompleteNewOne) {
  const std::string out = p("log.csv");
  const std::string old_text = "# an earlier log\ntime_s,pressure_kpa,fiber\n0,1,2\n";
  // How long a whole run takes here, so the moments cover it (sanitizer builds are slower).
  const auto t0 = ChildProcess::Clock::now();
  std::vector<std::string> cmd = {PAMCTL_TOOL_PATH, "track", "--controller", "pid",
                                  "--estimator",    "truth", "--reference",  "random",
                                  "--load-n",       "1.7",   "--duration-s", "300",
                                  "--out",          out};
  {
    ChildProcess whole(cmd);
    ASSERT_EQ(whole.wait_exit(60s), 0) << whole.output();
  }
  const auto run_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(ChildProcess::Clock::now() - t0);
  const std::size_t rows = read_rig_log(out).rows();
  ASSERT_EQ(rows, 3000u);
  int completed = 0, stopped = 0;
  for (int k = 0; k < 12; ++k) {
    write_text(out, old_text);
    const int sig = k % 2 == 0 ? SIGINT : SIGTERM;
    ChildProcess run(cmd);
    std::this_thread::sleep_for(run_ms * k / 6);  // 0 ... 180 % of a run
    run.signal(sig);
    const auto code = run.wait_exit(60s);
    ASSERT_TRUE(code.has_value());
    const std::string now = slurp(out);
    if (*code == 0) {
      ++completed;
      EXPECT_EQ(read_rig_log(out).rows(), rows) << "moment " << k;
    } else {
      ++stopped;
      EXPECT_EQ(*code, 128 + sig) << "moment " << k << ": " << run.output();
      // Stopped during the write: the signal waits for the rename, so the log is complete.
      if (now != old_text) {
        EXPECT_EQ(read_rig_log(out).rows(), rows) << "moment " << k;
      }
    }
    EXPECT_EQ(entries(), std::vector<std::string>{"log.csv"}) << "moment " << k;
  }
  std::printf("track: a run takes %lld ms; %d of 12 runs completed, %d stopped by the signal\n",
              static_cast<long long>(run_ms.count()), completed, stopped);
  // Which moments complete depends on the machine's load; the invariants above hold for each.
  EXPECT_GT(stopped, 0);
}

#ifdef PAMCTL_TEST_FASTDDS
std::vector<std::string> node(const std::string& which, int domain, const std::string& log) {
  std::vector<std::string> c = {
      PAMCTL_TOOL_PATH, "node", which,         "--domain", std::to_string(domain),
      "--rate-hz",      "10",   "--transport", "loopback"};
  if (which == "control") {
    for (const char* a : {"--estimator", "truth", "--controller", "pid", "--reference", "step"})
      c.push_back(a);
    c.push_back("--log");
    c.push_back(log);
  }
  return c;
}

// Every row of a control log is complete: the right number of fields, and it parses.
void expect_complete_log(const std::string& path, const std::string& where) {
  const std::string text = slurp(path);
  ASSERT_FALSE(text.empty()) << where;
  EXPECT_EQ(text.back(), '\n') << where << ": the last row is cut";
  const Dataset d = parse_rig_log(text, path);
  // Stopped before the first sample: the header only.
  if (d.rows() == 0) {
    EXPECT_NE(text.find("time_s,seq,"), std::string::npos) << where;
    return;
  }
  EXPECT_TRUE(d.has_numeric("seq")) << where;
  EXPECT_TRUE(d.has_text("status")) << where;
}

TEST_F(Signals, NodesStoppedAtAnyMomentExitCleanlyWithACompleteLog) {
  constexpr int kDomain = 71;
  const std::string log = p("control.csv");
  int clean = 0;
  for (int k = 0; k < 8; ++k) {
    std::filesystem::remove(log);
    const int sig = k % 2 == 0 ? SIGINT : SIGTERM;
    ChildProcess rig(node("rig", kDomain, ""));
    ChildProcess control(node("control", kDomain, log));
    // 0 s (during start-up) ... 2.8 s (running); the rig is stopped at another moment.
    std::this_thread::sleep_for(std::chrono::milliseconds(400 * k));
    const auto signalled = ChildProcess::Clock::now();
    control.signal(sig);
    std::this_thread::sleep_for(std::chrono::milliseconds(50 * k));
    rig.signal(sig);
    const auto c = control.wait_exit(20s), r = rig.wait_exit(20s);
    ASSERT_TRUE(c.has_value() && r.has_value()) << "moment " << k;
    const std::string where = "moment " + std::to_string(k);
    // 0, or killed by the signal before the handler was installed: then no log exists yet.
    // Once the node has said it is up, the handler is in place: the stop must be clean.
    const auto up = control.wait_line("control: control_waiting", 0ms);
    if (up && up->time < signalled) {
      EXPECT_EQ(*c, 0) << where << ": signalled after start-up: " << control.output();
    }
    if (*c == 0) {
      ++clean;
      EXPECT_NE(control.output().find("control: summary:"), std::string::npos) << control.output();
      if (std::filesystem::exists(log)) {
        expect_complete_log(log, where);
      }
    } else {
      EXPECT_EQ(*c, 128 + sig) << where << ": " << control.output();
      EXPECT_FALSE(std::filesystem::exists(log)) << where;
    }
    EXPECT_TRUE(*r == 0 || *r == 128 + sig) << where << ": " << rig.output();
    for (const auto& e : entries()) EXPECT_EQ(e, "control.csv") << where;
  }
  std::printf("nodes: %d of 8 control nodes stopped cleanly (exit 0)\n", clean);
  EXPECT_GE(clean, 1) << "the last moments are long after start-up";
}
#endif

}  // namespace
}  // namespace pamctl::test
