#pragma once
/// @file
/// Infrastructure of the `pamctl` command-line tool. Each subcommand lives in its own
/// `cmd_<name>.cpp` and registers itself with PAMCTL_REGISTER_COMMAND, so adding one touches
/// no other file.
///
/// Exit codes: 0 success, 2 bad input or usage (one line on stderr), 1 internal error.

#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>
#include <pamctl/error.hpp>

namespace pamctl::tool {

/// Adds one subcommand (with its options and callback) to the application.
using SetupFn = void (*)(CLI::App& app);

/// Registers a subcommand; called from static initialisers through PAMCTL_REGISTER_COMMAND.
bool register_command(const char* name, SetupFn setup);

/// Bad usage detected inside a callback (contradictory options, ...): exit code 2.
class UsageError : public pamctl::Error {
 public:
  using pamctl::Error::Error;
};

/// Progress of long work on stderr: a live bar redrawn in place on a terminal, plain lines
/// (at most one every `plain_interval_s`) otherwise.
class Progress {
 public:
  /// @param what  label, e.g. "simulate" or "train"
  /// @param total number of units of work (0 when unknown)
  Progress(std::string what, std::size_t total, double plain_interval_s = 5.0);
  ~Progress();
  /// Reports `done` units finished, with an optional extra text (e.g. "loss 0.012").
  void update(std::size_t done, std::string_view extra = {});
  /// Ends the bar with a final line.
  void finish(std::string_view extra = {});

 private:
  std::string what_;
  std::size_t total_;
  double interval_s_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace pamctl::tool

#define PAMCTL_TOOL_CONCAT2(a, b) a##b
#define PAMCTL_TOOL_CONCAT(a, b) PAMCTL_TOOL_CONCAT2(a, b)
/// Registers `setup` as the subcommand `name` of the pamctl tool.
#define PAMCTL_REGISTER_COMMAND(name, setup)                                     \
  namespace {                                                                    \
  [[maybe_unused]] const bool PAMCTL_TOOL_CONCAT(pamctl_registered_, __LINE__) = \
      ::pamctl::tool::register_command(name, setup);                             \
  }
