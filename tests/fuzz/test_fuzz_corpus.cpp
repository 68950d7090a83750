// Replays every fuzz target's corpus (seeds and past findings, tests/fuzz/corpus/<target>/)
// under ctest, so that a finding fixed once stays fixed in every build, the sanitizer one too.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "targets.hpp"

namespace pamctl::fuzz {
namespace {

namespace fs = std::filesystem;

TEST(FuzzCorpus, EveryTargetRunsCleanOnItsCorpus) {
  for (const auto& t : targets()) {
    const fs::path dir = fs::path(PAMCTL_FUZZ_CORPUS_DIR) / t.name;
    ASSERT_TRUE(fs::is_directory(dir)) << "no seed corpus for target " << t.name << " in " << dir;
    std::size_t files = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      std::ifstream in(entry.path(), std::ios::binary);
      std::ostringstream bytes;
      bytes << in.rdbuf();
      EXPECT_NO_THROW(t.run(bytes.str())) << t.name << ": " << entry.path();
      ++files;
    }
    EXPECT_GE(files, 3u) << "target " << t.name << " needs a few seeds";
  }
}

TEST(FuzzCorpus, HarnessPassesValidInputAndPropagatesFindings) {
  // The target must be able to fail: a valid log passes, and the harness turns an unexpected
  // exception into a finding instead of swallowing it.
  const FuzzTarget* rig_log = nullptr;
  for (const auto& t : targets())
    if (std::string(t.name) == "rig_log") rig_log = &t;
  ASSERT_NE(rig_log, nullptr);
  EXPECT_NO_THROW(rig_log->run("time_s,pressure_kpa,fiber\n0,1,2\n"));
  EXPECT_NO_THROW(rig_log->run("not a rig log"));
  EXPECT_THROW(with_file("x", [](const std::string&) { throw FuzzFinding("seen"); }), FuzzFinding);
}

}  // namespace
}  // namespace pamctl::fuzz
