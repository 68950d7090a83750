// SIGINT/SIGTERM while write_file_atomically() runs (docs/errors.md, "Stopping pamctl"): the
// signal takes effect only once the new file is in place, so a stopped program leaves either the
// old file or the complete new one, and never a temporary file.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/rig_log.hpp>

#include "../tool/tool_runner.hpp"

namespace pamctl {
namespace {

using test::slurp;
namespace fs = std::filesystem;

class WriteSignals : public test::ScratchTest {};

// A child rewrites an 8 MiB file over and over (each write takes milliseconds: write + fsync);
// the parent stops it at a different moment each round. Whatever the moment, the child dies of
// the signal with the target holding one complete version and no temporary file beside it.
TEST_F(WriteSignals, StopSignalDuringAWriteLeavesACompleteFileAndNoTemporary) {
  const fs::path out = dir_ / "big.csv";
  const std::string old_text = "# the previous file\n";
  const std::string new_text(8u << 20, 'x');
  int killed = 0;
  for (int round = 0; round < 12; ++round) {
    { std::ofstream(out, std::ios::binary) << old_text; }
    const int sig = round % 2 == 0 ? SIGINT : SIGTERM;
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::signal(sig, SIG_DFL);
      for (;;) write_file_atomically(out.string(), new_text);
    }
    // 0 ... 55 ms: before the first write starts, inside it, or between two writes.
    std::this_thread::sleep_for(std::chrono::milliseconds(5 * round));
    ASSERT_EQ(::kill(pid, sig), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "round " << round << ": status " << status;
    EXPECT_EQ(WTERMSIG(status), sig);
    killed += WIFSIGNALED(status) ? 1 : 0;
    const std::string now = slurp(out);
    EXPECT_TRUE(now == old_text || now == new_text)
        << "round " << round << ": a partial file of " << now.size() << " bytes";
    EXPECT_EQ(entries(), std::vector<std::string>{"big.csv"}) << "round " << round;
  }
  EXPECT_EQ(killed, 12);
}

// The caller's signal mask is restored: after a write, SIGINT is deliverable again.
TEST_F(WriteSignals, MaskIsRestoredAfterTheWrite) {
  write_file_atomically((dir_ / "a.txt").string(), "a\n");
  sigset_t now;
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, nullptr, &now), 0);
  EXPECT_EQ(sigismember(&now, SIGINT), 0);
  EXPECT_EQ(sigismember(&now, SIGTERM), 0);
  // A failed write restores it too.
  EXPECT_THROW(write_file_atomically((dir_ / "no" / "b.txt").string(), "b\n"), IoError);
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, nullptr, &now), 0);
  EXPECT_EQ(sigismember(&now, SIGINT), 0);
}

}  // namespace
}  // namespace pamctl
