// `pamctl node list` and `pamctl node echo` against real `pamctl node rig` / `node control`
// processes on Fast DDS over 127.0.0.1: what a user types to see what is on a domain.

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"

using namespace std::chrono_literals;
using pamctl::test::ChildProcess;

namespace {

constexpr int kDomainList = 118;
constexpr int kDomainEcho = 119;
constexpr int kDomainMuscles = 142;

std::vector<std::string> node(const char* kind, int domain, const char* rig,
                              std::vector<std::string> extra) {
  std::vector<std::string> c = {
      PAMCTL_TOOL_PATH, "node", kind,          "--domain", std::to_string(domain), "--rig", rig,
      "--rate-hz",      "20",   "--transport", "loopback"};
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// A short-lived pamctl command (node list, node echo) run to its end.
std::pair<int, std::string> run_to_end(std::vector<std::string> argv) {
  return pamctl::test::run_to_end(std::move(argv), 60s);
}

}  // namespace

TEST(NodeInspect, ListShowsEachRigsTopicsWithTheNodesThatWriteAndReadThem) {
  ChildProcess rig(node("rig", kDomainList, "left", {"--duration-s", "30"}));
  ChildProcess control(node("control", kDomainList, "left",
                            {"--estimator", "truth", "--controller", "constant", "--command-kpa",
                             "100", "--reference-mm", "90", "--duration-s", "30"}));
  ChildProcess other(node("rig", kDomainList, "right", {"--ros2", "--duration-s", "30"}));
  ASSERT_TRUE(control.wait_line("control_running", 20s)) << control.output();

  const auto [code, out] =
      run_to_end({PAMCTL_TOOL_PATH, "node", "list", "--domain", std::to_string(kDomainList),
                  "--transport", "loopback", "--listen-s", "2", "--format", "json"});
  ASSERT_EQ(code, 0) << out;
  const auto j = nlohmann::json::parse(out);
  std::map<std::string, nlohmann::json> rigs;
  for (const auto& r : j["rigs"])
    rigs[r["rig"].get<std::string>() + "/" + r["naming"].get<std::string>()] = r;
  ASSERT_TRUE(rigs.count("left/native")) << out;
  ASSERT_TRUE(rigs.count("right/ros2")) << out;
  bool sensor_seen = false, command_seen = false;
  for (const auto& t : rigs["left/native"]["topics"]) {
    if (t["kind"] == "sensor") {
      sensor_seen = true;
      EXPECT_EQ(t["type"], "pamctl_msgs::msg::SensorSample");
      EXPECT_EQ(t["writers"], nlohmann::json::array({"pamctl_rig_left"}));
      EXPECT_EQ(t["readers"], nlohmann::json::array({"pamctl_control_left"}));
    }
    if (t["kind"] == "pressure_command") {
      command_seen = true;
      EXPECT_EQ(t["writers"], nlohmann::json::array({"pamctl_control_left"}));
      EXPECT_EQ(t["readers"], nlohmann::json::array({"pamctl_rig_left"}));
    }
  }
  EXPECT_TRUE(sensor_seen && command_seen) << out;
  for (const auto& t : rigs["right/ros2"]["topics"])
    if (t["kind"] == "sensor") {
      EXPECT_EQ(t["type"], "pamctl_msgs::msg::dds_::SensorSample_");
    }

  // The text form names the same nodes.
  const auto [text_code, text] =
      run_to_end({PAMCTL_TOOL_PATH, "node", "list", "--domain", std::to_string(kDomainList),
                  "--transport", "loopback", "--listen-s", "2"});
  ASSERT_EQ(text_code, 0) << text;
  EXPECT_NE(text.find("left\n"), std::string::npos) << text;
  EXPECT_NE(text.find("right (ROS 2 names)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("sensor           writers: pamctl_rig_left; readers: pamctl_control_left"),
            std::string::npos)
      << text;
}

// A node hosting two muscles (arm/biceps, arm/triceps) on one participant: list shows each as a
// rig of its own, the participant as the writer of both, and echo reads one muscle's topics.
TEST(NodeInspect, ListAndEchoSeeEachMuscleOfANodeHostingSeveral) {
  ChildProcess rig(
      node("rig", kDomainMuscles, "arm/biceps", {"--rig", "arm/triceps", "--duration-s", "30"}));
  ASSERT_TRUE(rig.wait_line("rig_waiting: rig arm/triceps", 20s)) << rig.output();
  const auto [code, out] =
      run_to_end({PAMCTL_TOOL_PATH, "node", "list", "--domain", std::to_string(kDomainMuscles),
                  "--transport", "loopback", "--listen-s", "2", "--format", "json"});
  ASSERT_EQ(code, 0) << out;
  std::map<std::string, nlohmann::json> rigs;
  const auto listed = nlohmann::json::parse(out);
  for (const auto& r : listed["rigs"]) rigs[r["rig"].get<std::string>()] = r;
  ASSERT_EQ(rigs.size(), 2u) << out;
  for (const char* muscle : {"arm/biceps", "arm/triceps"}) {
    ASSERT_TRUE(rigs.count(muscle)) << out;
    bool sensor_seen = false;
    for (const auto& t : rigs[muscle]["topics"])
      if (t["kind"] == "sensor") {
        sensor_seen = true;
        EXPECT_EQ(t["writers"], nlohmann::json::array({"pamctl_rig_arm/biceps,arm/triceps"}));
      }
    EXPECT_TRUE(sensor_seen) << out;
  }
  const auto [echo_code, echo] = run_to_end({PAMCTL_TOOL_PATH, "node", "echo", "sensor", "--domain",
                                             std::to_string(kDomainMuscles), "--rig", "arm/triceps",
                                             "--transport", "loopback", "--count", "3"});
  ASSERT_EQ(echo_code, 0) << echo;
  EXPECT_EQ(lines_of(echo).size(), 4u) << echo;
  rig.signal(SIGINT);
  EXPECT_EQ(rig.wait_exit(10s), 0) << rig.output();
}

TEST(NodeInspect, EchoPrintsTheRigsSamplesInOrderAndStopsAfterCount) {
  ChildProcess rig(node("rig", kDomainEcho, "rig1", {"--load-n", "1.7", "--duration-s", "30"}));
  ASSERT_TRUE(rig.wait_line("rig_waiting", 20s)) << rig.output();
  const auto [code, out] =
      run_to_end({PAMCTL_TOOL_PATH, "node", "echo", "--domain", std::to_string(kDomainEcho),
                  "--transport", "loopback", "sensor", "--count", "6"});
  ASSERT_EQ(code, 0) << out;
  const std::vector<std::string> lines = lines_of(out);
  ASSERT_EQ(lines.size(), 7u) << out;
  EXPECT_EQ(lines[0], "stamp_ns,seq,pressure_kpa,fiber,load_n,length_mm");
  long long last_seq = -1;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> f;
    std::istringstream row(lines[i]);
    for (std::string x; std::getline(row, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 6u) << lines[i];
    const long long seq = std::stoll(f[1]);
    if (last_seq >= 0) {
      EXPECT_EQ(seq, last_seq + 1) << "consecutive samples, line " << i;
    }
    last_seq = seq;
    EXPECT_NEAR(std::stod(f[4]), 1.7, 0.2) << lines[i];  // the rig's load
  }

  // JSON lines, and the rig node's status (reliable, transient local: a late reader gets it).
  const auto [scode, status] =
      run_to_end({PAMCTL_TOOL_PATH, "node", "echo", "--domain", std::to_string(kDomainEcho),
                  "--transport", "loopback", "status", "--format", "json", "--count", "1"});
  ASSERT_EQ(scode, 0) << status;
  const auto j = nlohmann::json::parse(lines_of(status).at(0));
  EXPECT_EQ(j["state"], "rig_waiting") << status;
  EXPECT_NE(j["message"].get<std::string>().find("rig rig1"), std::string::npos) << status;
}

TEST(NodeInspect, BadOptionsAreRefusedBeforeJoiningTheDomain) {
  const auto [code, out] = run_to_end({PAMCTL_TOOL_PATH, "node", "echo", "sensors"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("TOPIC"), std::string::npos) << out;
  EXPECT_NE(out.find("did you mean 'sensor'"), std::string::npos) << out;
  // Each command's own formats only: echo has no "text", list no "csv".
  const auto [fcode, fout] = run_to_end({PAMCTL_TOOL_PATH, "node", "echo", "--format", "text"});
  EXPECT_EQ(fcode, 2) << fout;
  EXPECT_NE(fout.find("--format"), std::string::npos) << fout;
  const auto [gcode, gout] = run_to_end({PAMCTL_TOOL_PATH, "node", "list", "--format", "csv"});
  EXPECT_EQ(gcode, 2) << gout;
  const auto [lcode, lout] = run_to_end({PAMCTL_TOOL_PATH, "node", "list", "--listen-s", "0"});
  EXPECT_EQ(lcode, 2) << lout;
  EXPECT_NE(lout.find("--listen-s"), std::string::npos) << lout;
}
