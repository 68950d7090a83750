// SIGINT and SIGTERM at any moment (docs/errors.md, "Stopping pamctl"):
// - `pamctl track` stops the loop after the current tick, writes the partial log (complete
//   rows, through write_file_atomically()), prints the summary of the ticks run and exits
//   128 + signal (130 / 143), like `pamctl train`. A signal that arrives before the handler is
//   installed (the first milliseconds) ends the process with the same status and leaves the
//   previous log untouched. Never a half-written or temporary file.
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

// All the output of an exited child: its exit can be seen before the reader thread has read the
// last lines from the pipe, so wait for the end of the stream first.
std::string all_output(ChildProcess& c) {
  (void)c.wait_line("\x01 (a line no child prints)", std::chrono::milliseconds(10000));
  return c.output();
}

// The number after "after " in "track: stopped by SIGINT after 123 of 1000000 ticks".
long stopped_after_ticks(const std::string& output) {
  const auto at = output.find("track: stopped by ");
  if (at == std::string::npos) return -1;
  const auto after = output.find(" after ", at);
  return after == std::string::npos ? -1 : std::stol(output.substr(after + 7));
}

// A run that would take hours (2e4 s at 10 Hz: seconds of CPU here), signalled at 10 moments from
// before main to well into the run; each stop is checked.
TEST_F(Signals, TrackStoppedAtAnyMomentWritesThePartialLogAndTheSummary) {
  const std::string out = p("log.csv");
  const std::string old_text = "# an earlier log\ntime_s,pressure_kpa,fiber\n0,1,2\n";
  const std::vector<std::string> cmd = {PAMCTL_TOOL_PATH, "track", "--controller", "pid",
                                        "--estimator",    "truth", "--reference",  "step",
                                        "--load-n",       "1.7",   "--duration-s", "20000",
                                        "--out",          out};
  int partial = 0;
  for (int k = 0; k < 10; ++k) {
    const std::string where = "moment " + std::to_string(k);
    // Every other run finds an earlier log at --out: it is kept, and the partial log goes
    // beside it (docs/errors.md, "Data safety"); else the partial log is --out itself.
    const bool earlier = k % 4 < 2;
    const std::string written = earlier ? p("log.interrupted.csv") : out;
    fs::remove(out);
    fs::remove(p("log.interrupted.csv"));
    if (earlier) write_text(out, old_text);
    const int sig = k % 2 == 0 ? SIGINT : SIGTERM;
    ChildProcess run(cmd);
    std::this_thread::sleep_for(std::chrono::milliseconds(k * k * 25));  // 0 ... 2 s
    run.signal(sig);
    const auto code = run.wait_exit(60s);
    ASSERT_TRUE(code.has_value()) << where;
    const std::string output = all_output(run);
    EXPECT_EQ(*code, 128 + sig) << where << ": " << output;
    if (earlier) {
      EXPECT_EQ(slurp(out), old_text) << where << ": the earlier log was replaced";
    }
    if (!fs::exists(written)) {
      // Ended before the handler was in place: nothing was written.
      EXPECT_EQ(output.find("track: stopped by"), std::string::npos) << where;
      EXPECT_EQ(entries(),
                earlier ? std::vector<std::string>{"log.csv"} : std::vector<std::string>{})
          << where;
      continue;
    }
    EXPECT_EQ(entries(), earlier ? (std::vector<std::string>{"log.csv", "log.interrupted.csv"})
                                 : std::vector<std::string>{"log.csv"})
        << where;
    const std::string now = slurp(written);
    ++partial;
    ASSERT_EQ(now.back(), '\n') << where << ": the last row is cut";
    const Dataset log = read_rig_log(written, RigLogReadOptions{{"time_s"}});
    EXPECT_EQ(log.meta("interrupted"), sig == SIGINT ? "SIGINT" : "SIGTERM") << where;
    EXPECT_EQ(static_cast<long>(log.rows()), stopped_after_ticks(output))
        << where << ": " << output;
    EXPECT_LT(log.rows(), 1000000u) << where;
    // (Stopped between the handler's installation and the first tick: a header-only log, whose
    // columns carry no type.)
    if (log.rows() > 0) {
      EXPECT_TRUE(log.has_text("status") && log.has_text("estimate_status")) << where;
    }
    // The summary of the ticks run was printed.
    EXPECT_NE(output.find("tracking RMSE"), std::string::npos) << where;
    EXPECT_NE(output.find("interrupted      after"), std::string::npos) << where;
    if (log.rows() > 1) {
      const auto& t = log.numeric("time_s");
      EXPECT_NEAR(t[1] - t[0], 0.1, 1e-9) << where;
    }
  }
  std::printf("track: %d of 10 signalled runs wrote a partial log\n", partial);
  EXPECT_GE(partial, 3) << "the later moments are long after start-up";
}

// A run that ends before the signal: exit 0 and the complete log, no "interrupted".
TEST_F(Signals, TrackRunToItsEndIsNotMarkedInterrupted) {
  const std::string out = p("log.csv");
  ChildProcess run({PAMCTL_TOOL_PATH, "track", "--controller", "pid", "--estimator", "truth",
                    "--reference", "step", "--load-n", "1.7", "--duration-s", "30", "--format",
                    "json", "--out", out});
  ASSERT_EQ(run.wait_exit(60s), 0) << all_output(run);
  const Dataset log = read_rig_log(out);
  EXPECT_EQ(log.rows(), 300u);
  EXPECT_EQ(log.meta("interrupted", "no"), "no");
  const std::string output = all_output(run);
  EXPECT_NE(output.find("\"interrupted\": false"), std::string::npos) << output;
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
    ASSERT_TRUE(c.has_value() && r.has_value())
        << "moment " << k << ": " << (c ? "" : "control node still running; ")
        << (r ? "" : "rig node still running; ") << "control output: " << control.output()
        << " rig output: " << rig.output();
    const std::string where = "moment " + std::to_string(k);
    // 0, or killed by the signal before the handler was installed: then no log exists yet.
    // Once the node has said it is up, the handler is in place: the stop must be clean.
    const auto up = control.wait_line("control: control_waiting", 0ms);
    if (up && up->time < signalled) {
      EXPECT_EQ(*c, 0) << where << ": signalled after start-up: " << control.output();
    }
    if (*c == 0) {
      ++clean;
      EXPECT_NE(all_output(control).find("control: summary:"), std::string::npos)
          << control.output();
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
