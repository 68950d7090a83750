// Data safety (docs/errors.md, "Data safety"): no command of the `pamctl` tool ever destroys a
// user's data. Real processes on real files in a scratch folder: outputs that are inputs (by
// path, symlink or hard link), special files made with mknod/mkfifo/bind in the scratch folder
// (never the machine's own /dev), symlinks, hard links, `-` for standard output, missing
// folders, and signals at several moments of every long command. Existing files are compared
// byte for byte.
#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/rig_log.hpp>

#include "../transport/child_process.hpp"
#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

using namespace std::chrono_literals;

struct stat lstat_of(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(::lstat(path.c_str(), &st), 0) << path;
  return st;
}

// A small rig log with everything train, identify and track read (command, load, length).
std::string small_log() {
  std::string s = "time_s,command_kpa,pressure_kpa,fiber,load_n,length_mm\n";
  char line[200];
  double p = 0.0;
  for (int i = 0; i < 300; ++i) {
    const double cmd = (i / 30) % 2 == 0 ? 50.0 + 20.0 * (i / 60) : 200.0;
    p += 0.4 * (cmd - p);
    const double l = 100.0 - 0.05 * p;
    std::snprintf(line, sizeof line, "%.1f,%.3f,%.3f,%.6f,1.5,%.6f\n", 0.1 * i, cmd, p,
                  0.9 - 0.002 * (100.0 - l) + 0.0001 * (i % 7), l);
    s += line;
  }
  return s;
}

class DataSafety : public ToolTest {
 protected:
  void SetUp() override {
    ToolTest::SetUp();
    write_text(p("data.csv"), small_log());
    const ToolResult r =
        run("train --model linear --data " + p("data.csv") + " --out " + p("model.json"));
    ASSERT_EQ(r.code, 0) << r.err;
    write_text(p("ref.csv"), "time_s,reference_mm\n0,95\n10,92\n20,95\n");
  }

  // Runs a command that must be refused before it does anything: exit 2, one line on stderr
  // holding every `parts`, every file of the folder byte for byte as before, none added.
  void expect_refused(const std::string& args, const std::vector<std::string>& parts) {
    SCOPED_TRACE("pamctl " + args);
    std::vector<std::pair<std::string, std::string>> before;
    for (const auto& name : entries())
      if (fs::is_regular_file(fs::symlink_status(p(name))))
        before.emplace_back(name, slurp(p(name)));
    const std::vector<std::string> names_before = entries();
    const ToolResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line:\n" << r.err;
    for (const auto& part : parts)
      EXPECT_NE(r.err.find(part), std::string::npos) << "'" << part << "' in " << r.err;
    EXPECT_EQ(entries(), names_before) << "a file was added or removed";
    for (const auto& [name, text] : before)
      EXPECT_EQ(slurp(p(name)), text) << name << " was changed";
  }

  // A file in the scratch folder made by mknod; skips the test where the sandbox forbids it.
  bool make_node(const std::string& name, mode_t type, unsigned major_no, unsigned minor_no) {
    if (::mknod(p(name).c_str(), type | 0666, makedev(major_no, minor_no)) != 0) {
      ADD_FAILURE() << "mknod " << name << ": " << std::strerror(errno);
      return false;
    }
    return true;
  }
};

// ---------------------------------------------------------------------------------------------
// An output that is an input of the same command is refused before any work, for every command
// and every input option: by the same path, through a symlink and through a hard link.

TEST_F(DataSafety, AnOutputThatIsAnInputIsRefusedForEveryCommand) {
  const std::string d = p("data.csv"), m = p("model.json"), r = p("ref.csv");
  ASSERT_EQ(run("identify --data " + d + " --out " + p("plant.json")).code, 0);
  const std::string pl = p("plant.json");
  struct Case {
    std::string args, output, input;
  };
  const std::vector<Case> cases = {
      {"train --model linear --data " + d + " --out " + d, "--out", "--data"},
      {"train --model linear --data " + p("ref.csv") + " --data " + d + " --out " + d, "--out",
       "--data"},
      {"train --model linear --data " + d + " --out " + p("m2.json") + " --log " + d, "--log",
       "--data"},
      {"predict --model " + m + " --data " + d + " --out " + m, "--out", "--model"},
      {"predict --model " + m + " --data " + d + " --out " + d, "--out", "--data"},
      {"identify --data " + d + " --out " + d, "--out", "--data"},
      {"identify --data " + d + " --regulator-from " + pl + " --out " + pl, "--out",
       "--regulator-from"},
      {"track --controller pid --estimator truth --reference " + r + " --load-n 1 --out " + r,
       "--out", "--reference"},
      {"track --controller pid --estimator " + m + " --reference step --load-n 1 --out " + m,
       "--out", "--estimator"},
      {"track --controller mpc --estimator truth --plant " + pl +
           " --reference step --load-n 1 --out " + pl,
       "--out", "--plant"},
  };
  for (const Case& c : cases)
    expect_refused(c.args, {c.output, c.input, "same file", "never writes over its inputs"});
}

TEST_F(DataSafety, AnInputReachedThroughASymlinkOrAHardLinkIsStillAnInput) {
  fs::create_symlink(p("data.csv"), p("link.csv"));
  fs::create_hard_link(p("data.csv"), p("hard.csv"));
  fs::create_directory(p("sub"));
  fs::create_symlink("../data.csv", p("sub/rel.csv"));
  for (const std::string out : {"link.csv", "hard.csv", "sub/rel.csv"}) {
    expect_refused(
        "predict --model " + p("model.json") + " --data " + p("data.csv") + " --out " + p(out),
        {"--out", "--data", "same file"});
    // And the other way round: the input named by the link, the output by its target.
    expect_refused(
        "predict --model " + p("model.json") + " --data " + p(out) + " --out " + p("data.csv"),
        {"--out", "--data", "same file"});
  }
}

TEST_F(DataSafety, TwoOutputsOfOneCommandMustDiffer) {
  expect_refused("train --model linear --data " + p("data.csv") + " --out " + p("o.json") +
                     " --log " + p("o.json"),
                 {"--log", "--out", "its own file"});
}

// ---------------------------------------------------------------------------------------------
// Special files: written in place, never replaced.

TEST_F(DataSafety, ACharacterDeviceIsWrittenInPlaceNeverReplaced) {
  ASSERT_TRUE(make_node("null", S_IFCHR, 1, 3));  // what /dev/null is
  const auto before = lstat_of(p("null"));
  const ToolResult r = run("simulate --protocol manual --out " + p("null"));
  EXPECT_EQ(r.code, 0) << r.err;
  const auto after = lstat_of(p("null"));
  EXPECT_TRUE(S_ISCHR(after.st_mode)) << "the device was replaced";
  EXPECT_EQ(after.st_ino, before.st_ino);
  EXPECT_EQ(after.st_rdev, before.st_rdev);
  EXPECT_EQ(entries(), (std::vector<std::string>{"data.csv", "model.json", "null", "ref.csv"}));
}

TEST_F(DataSafety, AFullDeviceIsAnErrorAndStaysADevice) {
  ASSERT_TRUE(make_node("full", S_IFCHR, 1, 7));  // what /dev/full is
  const ToolResult r = run("simulate --protocol manual --out " + p("full"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(p("full")), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left"), std::string::npos) << r.err;
  EXPECT_TRUE(S_ISCHR(lstat_of(p("full")).st_mode)) << "the device was replaced";
}

TEST_F(DataSafety, ABlockDeviceIsRefused) {
  // Major 240 is reserved for local/experimental use: no driver behind it on this machine.
  ASSERT_TRUE(make_node("disk", S_IFBLK, 240, 0));
  expect_refused("simulate --protocol manual --out " + p("disk"), {p("disk"), "block device"});
  EXPECT_TRUE(S_ISBLK(lstat_of(p("disk")).st_mode));
}

TEST_F(DataSafety, AFifoIsWrittenInPlaceForItsReader) {
  ASSERT_EQ(::mkfifo(p("pipe").c_str(), 0666), 0) << std::strerror(errno);
  std::string received;
  std::thread reader([&] {
    const int fd = ::open(p("pipe").c_str(), O_RDONLY);
    char buf[4096];
    ssize_t n;
    while ((n = ::read(fd, buf, sizeof buf)) > 0) received.append(buf, static_cast<std::size_t>(n));
    ::close(fd);
  });
  const ToolResult r = run("predict --model " + p("model.json") + " --data " + p("data.csv") +
                           " --out " + p("pipe"));
  reader.join();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(S_ISFIFO(lstat_of(p("pipe")).st_mode)) << "the FIFO was replaced";
  const Dataset d = parse_rig_log(received, "fifo");
  EXPECT_EQ(d.rows(), 300u);
  EXPECT_TRUE(d.has_numeric("length_est_mm"));
}

TEST_F(DataSafety, ASocketIsWrittenInPlaceForItsListener) {
  const int srv = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(srv, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string path = p("sock");
  ASSERT_LT(path.size(), sizeof addr.sun_path);
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  ASSERT_EQ(::bind(srv, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(srv, 1), 0);
  std::string received;
  std::thread listener([&] {
    const int c = ::accept(srv, nullptr, nullptr);
    char buf[4096];
    ssize_t n;
    while (c >= 0 && (n = ::read(c, buf, sizeof buf)) > 0)
      received.append(buf, static_cast<std::size_t>(n));
    if (c >= 0) ::close(c);
  });
  const ToolResult r = run("simulate --protocol manual --out " + path);
  listener.join();
  ::close(srv);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(S_ISSOCK(lstat_of(path).st_mode)) << "the socket was replaced";
  EXPECT_GT(parse_rig_log(received, "socket").rows(), 100u);
}

TEST_F(DataSafety, DashIsStandardOutputForEveryStreamOutput) {
  // simulate: the rig log on stdout, no file named '-'.
  ToolResult r = run("simulate --protocol manual --out -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(parse_rig_log(r.out, "stdout").rows(), 100u);
  // train: the model file on stdout.
  r = run("train --model linear --data " + p("data.csv") + " --out -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).at("kind"), "linear");
  // predict: the rig log with the estimates.
  r = run("predict --model " + p("model.json") + " --data " + p("data.csv") + " --out -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(parse_rig_log(r.out, "stdout").has_numeric("length_est_mm"));
  // identify: the plant file on stdout, its summary on stderr.
  r = run("identify --data " + p("data.csv") + " --out -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out).contains("static_map")) << r.out;
  EXPECT_NE(r.err.find("identify:"), std::string::npos) << r.err;
  // track: the per-tick log on stdout, the summary (text or JSON) on stderr.
  r =
      run("track --controller pid --estimator truth --reference step --load-n 1.5 "
          "--duration-s 3 --format json --out -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(parse_rig_log(r.out, "stdout").rows(), 30u);
  EXPECT_NE(r.err.find("\"tracking_rmse_mm\""), std::string::npos) << r.err;
  EXPECT_EQ(entries(), (std::vector<std::string>{"data.csv", "model.json", "ref.csv"}));
}

// ---------------------------------------------------------------------------------------------
// Symlinks and hard links as outputs.

TEST_F(DataSafety, ASymlinkIsFollowedItsTargetReplacedAndTheLinkKept) {
  fs::create_directory(p("store"));
  write_text(p("store/target.csv"), "old\n");
  fs::create_symlink("store/target.csv", p("link.csv"));  // relative, as users make them
  const ToolResult r = run("simulate --protocol manual --out " + p("link.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(p("link.csv"))) << "the link was replaced by a file";
  EXPECT_EQ(fs::read_symlink(p("link.csv")), "store/target.csv");
  EXPECT_GT(read_rig_log(p("store/target.csv")).rows(), 100u);
  EXPECT_EQ(fs::directory_iterator(p("store")) == fs::directory_iterator(), false);
  std::vector<std::string> in_store;
  for (const auto& e : fs::directory_iterator(p("store"))) in_store.push_back(e.path().filename());
  EXPECT_EQ(in_store, std::vector<std::string>{"target.csv"}) << "a temporary file was left";
}

TEST_F(DataSafety, DanglingSymlinksLoopsHardLinksAndFoldersAreRefused) {
  fs::create_symlink("nowhere/x.csv", p("dangling.csv"));
  expect_refused("simulate --protocol manual --out " + p("dangling.csv"),
                 {"--out", p("dangling.csv"), "nowhere/x.csv", "does not exist"});
  fs::create_symlink("loop_b", p("loop_a"));
  fs::create_symlink("loop_a", p("loop_b"));
  expect_refused("simulate --protocol manual --out " + p("loop_a"), {"--out", "symlink loop"});
  write_text(p("shared.csv"), "mine\n");
  fs::create_hard_link(p("shared.csv"), p("other_name.csv"));
  expect_refused("simulate --protocol manual --out " + p("shared.csv"),
                 {"--out", "2 hard links", "write to a new name"});
  fs::create_directory(p("folder"));
  expect_refused("simulate --protocol manual --out " + p("folder"), {"--out", "is a folder"});
}

TEST_F(DataSafety, AMissingFolderIsFoundBeforeAnyWork) {
  // 60 epochs would take a while; the refusal must come first, with no epoch run.
  const ToolResult r = run("train --model mlp --preset fast --epochs 60 --data " + p("data.csv") +
                           " --out " + p("no/such/folder/m.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("folder '" + p("no/such/folder") + "' does not exist"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("train:"), std::string::npos) << "work was done first:\n" << r.err;
  expect_refused("train --model linear --data " + p("data.csv") + " --out " + p("m.json") +
                     " --log " + p("nolog/l.csv"),
                 {"--log", "does not exist"});
}

TEST_F(DataSafety, AnEmptyOutputPathIsRefusedBeforeAnyWork) {
  expect_refused("simulate --protocol manual --out ''", {"--out", "the path is empty"});
  expect_refused("train --model linear --data " + p("data.csv") + " --out ''",
                 {"--out", "the path is empty"});
}

TEST_F(DataSafety, AnUnwritableFolderIsFoundBeforeAnyWork) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into any folder";
  fs::create_directory(p("ro"));
  fs::permissions(p("ro"), fs::perms::owner_read | fs::perms::owner_exec);
  expect_refused("simulate --protocol manual --out " + p("ro/x.csv"), {"--out", "not writable"});
  fs::permissions(p("ro"), fs::perms::owner_all);
}

TEST_F(DataSafety, AReplacedFileKeepsItsPermissions) {
  write_text(p("kept.csv"), "old\n");
  fs::permissions(p("kept.csv"),
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  ASSERT_EQ(run("simulate --protocol manual --out " + p("kept.csv")).code, 0);
  EXPECT_EQ(fs::status(p("kept.csv")).permissions(),
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
}

// ---------------------------------------------------------------------------------------------
// Interruptions never replace good results.

// Everything a child printed, once its output stream has ended.
std::string all_output(ChildProcess& c) {
  (void)c.wait_line("\x01 (a line no child prints)", 10000ms);
  return c.output();
}

// The epochs in a training log: its lines after the header (and after the provenance lines,
// `# key=value`, before it).
std::size_t epoch_rows(const std::string& path) {
  std::istringstream in(slurp(path));
  std::string line;
  std::size_t rows = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      EXPECT_EQ(line.rfind("epoch,", 0), 0u) << path << ": " << line;
      header = true;
      continue;
    }
    ++rows;
  }
  return rows;
}

// Waits until the training log growing at `path` holds an epoch.
bool wait_for_an_epoch(const std::string& path) {
  const auto end = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(path) && epoch_rows(path) >= 1) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST_F(DataSafety, TrainStoppedKeepsAnExistingModelAndLogAndWritesTheBestWeightsBeside) {
  const std::string good = "{\"an earlier\": \"model\"}\n", good_log = "epoch\n1\n";
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    write_text(p("good.json"), good);
    write_text(p("train.csv"), good_log);
    ChildProcess train({PAMCTL_TOOL_PATH, "train", "--model", "mlp", "--preset", "fast", "--hidden",
                        "8", "--epochs", "100000", "--data", p("data.csv"), "--out", p("good.json"),
                        "--log", p("train.csv")});
    // Wait for the first epoch: the partial log has one row then.
    ASSERT_TRUE(wait_for_an_epoch(p("train.partial.csv"))) << train.output();
    train.signal(sig);
    const auto code = train.wait_exit(60s);
    ASSERT_TRUE(code.has_value());
    const std::string output = all_output(train);
    EXPECT_EQ(*code, 128 + sig) << output;
    EXPECT_EQ(slurp(p("good.json")), good) << "the earlier model was replaced";
    EXPECT_EQ(slurp(p("train.csv")), good_log) << "the earlier log was replaced";
    EXPECT_NE(output.find("the best weights so far are in " + p("good.interrupted.json")),
              std::string::npos)
        << output;
    const auto model = nlohmann::json::parse(slurp(p("good.interrupted.json")));
    EXPECT_EQ(model.at("kind"), "mlp");
    EXPECT_GE(epoch_rows(p("train.interrupted.csv")), 1u);
    EXPECT_FALSE(fs::exists(p("train.partial.csv")));
    fs::remove(p("good.interrupted.json"));
    fs::remove(p("train.interrupted.csv"));
  }
}

// A signal at any moment of training, from before the handler is installed to well into the
// epochs: the earlier model is never replaced, and whatever was written is complete.
TEST_F(DataSafety, TrainStoppedAtAnyMomentNeverReplacesTheEarlierModel) {
  const std::string good = "{\"an earlier\": \"model\"}\n";
  int beside = 0;
  for (int k = 0; k < 6; ++k) {
    const std::string where = "moment " + std::to_string(k);
    write_text(p("good.json"), good);
    fs::remove(p("good.interrupted.json"));
    const int sig = k % 2 == 0 ? SIGINT : SIGTERM;
    ChildProcess train({PAMCTL_TOOL_PATH, "train", "--model", "mlp", "--preset", "fast", "--hidden",
                        "8", "--epochs", "100000", "--patience", "0", "--data", p("data.csv"),
                        "--out", p("good.json")});
    std::this_thread::sleep_for(std::chrono::milliseconds(k * k * 60));  // 0 ... 1.5 s
    train.signal(sig);
    const auto code = train.wait_exit(60s);
    ASSERT_TRUE(code.has_value()) << where;
    EXPECT_EQ(*code, 128 + sig) << where << ": " << all_output(train);
    EXPECT_EQ(slurp(p("good.json")), good) << where << ": the earlier model was replaced";
    if (fs::exists(p("good.interrupted.json"))) {
      ++beside;
      EXPECT_TRUE(nlohmann::json::accept(slurp(p("good.interrupted.json")))) << where;
    }
    for (const auto& e : entries())
      EXPECT_EQ(e.find(".tmp."), std::string::npos) << where << ": " << e << " left";
  }
  std::printf("train: %d of 6 signalled runs wrote the best weights beside the model\n", beside);
  EXPECT_GE(beside, 1) << "the later moments are well into training";
}

TEST_F(DataSafety, TrainStoppedWithANewOutputWritesItThere) {
  ChildProcess train({PAMCTL_TOOL_PATH, "train", "--model", "mlp", "--preset", "fast", "--hidden",
                      "8", "--epochs", "100000", "--patience", "0", "--data", p("data.csv"),
                      "--out", p("new.json"), "--log", p("new.csv")});
  ASSERT_TRUE(wait_for_an_epoch(p("new.partial.csv"))) << train.output();
  train.signal(SIGINT);
  ASSERT_EQ(train.wait_exit(60s), 130) << all_output(train);
  EXPECT_EQ(nlohmann::json::parse(slurp(p("new.json"))).at("kind"), "mlp");
  EXPECT_GE(epoch_rows(p("new.csv")), 1u);
  EXPECT_FALSE(fs::exists(p("new.interrupted.json")));
  EXPECT_FALSE(fs::exists(p("new.interrupted.csv")));
}

TEST_F(DataSafety, TrainKilledLeavesTheEarlierLogAndAPartialOneBeside) {
  write_text(p("train.csv"), "epoch\n1\n");
  ChildProcess train({PAMCTL_TOOL_PATH, "train", "--model", "mlp", "--preset", "fast", "--hidden",
                      "8", "--epochs", "100000", "--data", p("data.csv"), "--out", p("m2.json"),
                      "--log", p("train.csv")});
  ASSERT_TRUE(wait_for_an_epoch(p("train.partial.csv"))) << train.output();
  train.signal(SIGKILL);
  ASSERT_TRUE(train.wait_exit(60s).has_value());
  EXPECT_EQ(slurp(p("train.csv")), "epoch\n1\n");
  EXPECT_GE(epoch_rows(p("train.partial.csv")), 1u);
}

TEST_F(DataSafety, TrackStoppedKeepsAnExistingLogAndWritesThePartialOneBeside) {
  const std::string good = "# an earlier log\ntime_s,length_mm\n0,95\n";
  for (const int sig : {SIGINT, SIGTERM}) {
    write_text(p("log.csv"), good);
    ChildProcess track({PAMCTL_TOOL_PATH, "track", "--controller", "pid", "--estimator", "truth",
                        "--reference", "step", "--load-n", "1.7", "--duration-s", "20000", "--out",
                        p("log.csv")});
    std::this_thread::sleep_for(700ms);
    track.signal(sig);
    const auto code = track.wait_exit(60s);
    ASSERT_TRUE(code.has_value());
    const std::string output = all_output(track);
    EXPECT_EQ(*code, 128 + sig) << output;
    EXPECT_EQ(slurp(p("log.csv")), good) << "the earlier log was replaced";
    if (output.find("track: stopped by") != std::string::npos) {
      EXPECT_NE(output.find("this run's is in " + p("log.interrupted.csv")), std::string::npos)
          << output;
      const Dataset d = read_rig_log(p("log.interrupted.csv"), RigLogReadOptions{{"time_s"}});
      EXPECT_EQ(d.meta("interrupted"), sig == SIGINT ? "SIGINT" : "SIGTERM");
      fs::remove(p("log.interrupted.csv"));
    }
  }
}

// simulate and identify are short: a signal ends them with nothing written (or, when it comes
// during the write, after the complete file is in place); never a partial or temporary file.
TEST_F(DataSafety, SimulateAndIdentifyStoppedAtAnyMomentLeaveTheOldOutputOrACompleteNewOne) {
  write_text(p("big.csv"), small_log());
  const std::string old_text = "# an earlier output\ntime_s\n0\n";
  struct Cmd {
    std::vector<std::string> argv;
    bool json;
  };
  const std::vector<Cmd> cmds = {
      {{PAMCTL_TOOL_PATH, "simulate", "--protocol", "train", "--out", p("out.csv")}, false},
      {{PAMCTL_TOOL_PATH, "identify", "--data", p("big.csv"), "--out", p("out.csv")}, true},
  };
  for (const Cmd& cmd : cmds) {
    for (int k = 0; k < 6; ++k) {
      const std::string where = cmd.argv[1] + " at moment " + std::to_string(k);
      write_text(p("out.csv"), old_text);
      const int sig = k % 2 == 0 ? SIGINT : SIGTERM;
      ChildProcess run(cmd.argv);
      std::this_thread::sleep_for(std::chrono::milliseconds(k * k * 40));  // 0 ... 1 s
      run.signal(sig);
      const auto code = run.wait_exit(60s);
      ASSERT_TRUE(code.has_value()) << where;
      const std::string now = slurp(p("out.csv"));
      if (*code == 0) continue;  // it was done before the signal
      EXPECT_EQ(*code, 128 + sig) << where;
      if (now != old_text) {  // the signal came during the write: the new file is complete
        if (cmd.json)
          EXPECT_TRUE(nlohmann::json::accept(now)) << where;
        else
          EXPECT_NO_THROW((void)parse_rig_log(now, "out.csv")) << where;
      }
      for (const auto& e : entries())
        EXPECT_EQ(e.find(".tmp."), std::string::npos) << where << ": " << e << " left";
    }
  }
}

#ifdef PAMCTL_TEST_FASTDDS
// The control node's log grows beside its path: an earlier log survives a killed node, and a
// node stopped by a signal (its normal end) puts its complete log in place.
TEST_F(DataSafety, AControlNodeLogReplacesAnEarlierOneOnlyWhenComplete) {
  constexpr int kDomain = 73;
  const std::string good = "# an earlier log\ntime_s,length_mm\n0,95\n";
  for (const int sig : {SIGKILL, SIGINT}) {
    SCOPED_TRACE(sig == SIGKILL ? "SIGKILL" : "SIGINT");
    write_text(p("control.csv"), good);
    ChildProcess rig({PAMCTL_TOOL_PATH, "node", "rig", "--domain", std::to_string(kDomain),
                      "--rate-hz", "10", "--transport", "loopback"});
    ChildProcess control({PAMCTL_TOOL_PATH, "node", "control", "--domain", std::to_string(kDomain),
                          "--rate-hz", "10", "--transport", "loopback", "--estimator", "truth",
                          "--controller", "pid", "--reference", "step", "--log", p("control.csv")});
    ASSERT_TRUE(control.wait_line("control: control_running", 20s)) << control.output();
    std::this_thread::sleep_for(1s);
    EXPECT_EQ(slurp(p("control.csv")), good) << "the earlier log was touched while running";
    EXPECT_GT(slurp(p("control.partial.csv")).size(), good.size()) << "no rows while running";
    control.signal(sig);
    ASSERT_TRUE(control.wait_exit(20s).has_value());
    rig.signal(SIGINT);
    ASSERT_TRUE(rig.wait_exit(20s).has_value());
    if (sig == SIGKILL) {
      EXPECT_EQ(slurp(p("control.csv")), good) << "a killed node replaced the earlier log";
      EXPECT_TRUE(fs::exists(p("control.partial.csv")));
      fs::remove(p("control.partial.csv"));
    } else {
      const Dataset log = read_rig_log(p("control.csv"), RigLogReadOptions{{"time_s", "seq"}});
      EXPECT_GE(log.rows(), 5u);
      EXPECT_FALSE(fs::exists(p("control.partial.csv")));
    }
  }
}

TEST_F(DataSafety, AControlNodeLogThatIsAnInputIsRefused) {
  expect_refused("node control --estimator " + p("model.json") +
                     " --controller pid --reference step --log " + p("model.json"),
                 {"--log", "--estimator", "same file"});
}
#endif

}  // namespace
}  // namespace pamctl::test
