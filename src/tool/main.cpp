#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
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

}  // namespace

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
  std::fflush(stderr);
}

void Progress::finish(std::string_view extra) {
  if (finished_) return;
  last_ = std::chrono::steady_clock::time_point{};
  update(total_, extra);
  if (tty_) std::fputs("\n", stderr);
  finished_ = true;
}

}  // namespace pamctl::tool

int main(int argc, char** argv) {
  using namespace pamctl::tool;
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
  } catch (const CLI::ParseError& e) {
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
