#pragma once
// The JSON summary of a `pamctl track ... --format json` process run to its end (the tests
// that compare a loop over DDS or over the firmware chain with `pamctl track` on the simulator).
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"

namespace pamctl::test {

/// Runs `argv` (a `pamctl track ... --format json` command line) to its end, at most two
/// minutes; its summary, or null (with a test failure) when it printed none.
inline nlohmann::json track_summary(std::vector<std::string> argv) {
  const auto [code, out] = run_to_end(std::move(argv), std::chrono::seconds(120));
  EXPECT_EQ(code, 0) << out;
  const std::size_t brace = out.find('{');
  if (brace == std::string::npos) {
    ADD_FAILURE() << "no JSON summary in: " << out;
    return {};
  }
  return nlohmann::json::parse(out.substr(brace, out.rfind('}') - brace + 1));
}

}  // namespace pamctl::test
