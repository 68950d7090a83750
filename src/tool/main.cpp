#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

std::vector<std::pair<const char*, SetupFn>>& registry() {
  static std::vector<std::pair<const char*, SetupFn>> r;
  return r;
}

std::string format_eta(double s) {
  if (!(s >= 0.0) || s > 1e7) return "?";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

// StopSignals state, process-wide because a signal handler can only reach globals. Every
// member is a lock-free atomic, so the handler's stores are async-signal-safe.
constexpr int kMaxWatched = 4;
std::atomic<bool> g_stop_flag{false};
std::atomic<int> g_stop_signal{0};
std::atomic<int> g_watched[kMaxWatched];
std::atomic<int> g_watched_count{0};
std::atomic<bool> g_stop_signals_live{false};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the stop-signal handler needs lock-free atomics");

extern "C" void on_stop_signal(int sig) {
  int expected = 0;
  g_stop_signal.compare_exchange_strong(expected, sig);  // keep the first one
  g_stop_flag.store(true);
  // A second signal ends the process the usual way (sigaction is async-signal-safe).
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  const int n = g_watched_count.load();
  for (int i = 0; i < n; ++i) sigaction(g_watched[i].load(), &dfl, nullptr);
}

}  // namespace

StopSignals::StopSignals(std::initializer_list<int> signals) {
  if (signals.size() == 0 || signals.size() > static_cast<std::size_t>(kMaxSignals))
    throw std::logic_error("StopSignals: 1 to 4 signals expected");
  if (g_stop_signals_live.exchange(true))
    throw std::logic_error("StopSignals: only one instance at a time");
  g_stop_flag.store(false);
  g_stop_signal.store(0);
  for (const int sig : signals) {
    signals_[count_] = sig;
    g_watched[count_].store(sig);
    ++count_;
  }
  g_watched_count.store(count_);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int i = 0; i < count_; ++i) sigaddset(&sa.sa_mask, signals_[i]);  // one handler at a time
  sa.sa_flags = SA_RESTART;  // interrupted writes to the log or the terminal carry on
  for (int i = 0; i < count_; ++i) sigaction(signals_[i], &sa, &previous_[i]);
}

StopSignals::~StopSignals() {
  restore();
  g_stop_signals_live.store(false);
}

bool StopSignals::stop_requested() const noexcept { return g_stop_flag.load(); }

int StopSignals::signal_number() const noexcept { return g_stop_signal.load(); }

const char* StopSignals::signal_name() const noexcept {
  switch (signal_number()) {
    case 0:
      return "";
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    case SIGQUIT:
      return "SIGQUIT";
    default:
      return "signal";
  }
}

int StopSignals::exit_code() const noexcept {
  const int sig = signal_number();
  return sig == 0 ? 0 : 128 + sig;
}

std::atomic<bool>& StopSignals::flag() noexcept { return g_stop_flag; }

void StopSignals::restore() noexcept {
  if (restored_) return;
  restored_ = true;
  g_watched_count.store(0);
  for (int i = 0; i < count_; ++i) sigaction(signals_[i], &previous_[i], nullptr);
}

std::string interrupted_output(const std::string& path) {
  return holds_result(path) ? interrupted_path(path) : path;
}

NamedPath reference_input(const std::string& spec) {
  for (const char* builtin : {"step", "triangle", "sine", "random", "smooth-random"})
    if (spec == builtin) return {"--reference", ""};
  return {"--reference", spec};
}

std::vector<ProvenanceInput> describe_inputs(const std::vector<NamedPath>& inputs) {
  static const std::pair<const char*, const char*> kRoles[] = {{"--estimator", "model"},
                                                               {"--model", "model"},
                                                               {"--plant", "plant"},
                                                               {"--reference", "reference"},
                                                               {"--regulator-from", "regulator"},
                                                               {"--init", "init"},
                                                               {"--data", "data"}};
  std::vector<ProvenanceInput> out;
  for (const NamedPath& in : inputs) {
    if (in.path.empty()) continue;
    const char* role = "input";
    for (const auto& [option, r] : kRoles)
      if (in.option == option) role = r;
    out.push_back(describe_input(in.path, role));
  }
  return out;
}

bool register_command(const char* name, SetupFn setup) {
  registry().emplace_back(name, setup);
  return true;
}

Progress::Progress(std::string what, std::size_t total, double plain_interval_s)
    : what_(std::move(what)),
      total_(total),
      interval_s_(plain_interval_s),
      tty_(::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() {
  if (tty_ && !finished_) std::fputs("\n", stderr);
}

void Progress::update(std::size_t done, std::string_view extra) {
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  if (since_last < (tty_ ? 0.1 : interval_s_) && done != total_) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 0.0;
  const double eta = frac > 0.0 ? elapsed * (1.0 - frac) / frac : -1.0;
  std::string line = what_ + ": ";
  if (tty_ && total_ > 0) {
    constexpr int kWidth = 24;
    const int filled = static_cast<int>(frac * kWidth);
    line += "[" + std::string(static_cast<std::size_t>(filled), '#') +
            std::string(static_cast<std::size_t>(kWidth - filled), '.') + "] ";
  }
  line += std::to_string(done) + (total_ > 0 ? "/" + std::to_string(total_) : std::string());
  if (!extra.empty()) line += "  " + std::string(extra);
  line += "  elapsed " + format_eta(elapsed);
  if (total_ > 0) line += "  eta " + format_eta(eta);
  if (tty_)
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
  else
    std::fprintf(stderr, "%s\n", line.c_str());
  shown_ = true;
  std::fflush(stderr);
}

void Progress::finish(std::string_view extra) {
  if (finished_) return;
  last_ = std::chrono::steady_clock::time_point{};
  update(total_, extra);
  if (tty_) std::fputs("\n", stderr);
  finished_ = true;
}

void Progress::finish_if_shown(std::string_view extra) {
  if (shown_) finish(extra);
}

}  // namespace pamctl::tool

int main(int argc, char** argv) {
  using namespace pamctl::tool;
  set_invocation(argc, argv);  // recorded in every file this run writes
  CLI::App app{"pamctl: length estimation and control of smart pneumatic artificial muscles",
               "pamctl"};
  app.require_subcommand(1);
  app.set_version_flag("--version", PAMCTL_VERSION);
  auto& commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return std::string(a.first) < b.first; });
  for (const auto& [name, setup] : commands) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ExtrasError& e) {
    // an unknown option or subcommand: name the nearest known one
    std::cerr << "pamctl: " << explain_unexpected_arguments(app, e.what()) << "\n";
    return 2;
  } catch (const CLI::ConversionError& e) {
    std::cerr << "pamctl: " << explain_conversion_error(app, e.what()) << "\n";
    return 2;
  } catch (const CLI::ParseError& e) {
    // e.g. a mistyped subcommand ("A subcommand is required"): suggest the nearest one
    if (!app.remaining(true).empty()) {
      std::cerr << "pamctl: " << explain_unexpected_arguments(app, e.what()) << "\n";
      return 2;
    }
    std::cerr << "pamctl: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "pamctl: " << e.what() << "\n";
    return 2;
  } catch (const pamctl::Error& e) {
    std::cerr << "pamctl: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pamctl: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
