// The transport interface without DDS: topic and type names, options validation, and the
// in-process transport's delivery, queue bounds, transient-local status and writer counts.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/transport/in_process.hpp>
#include <pamctl/transport/transport.hpp>

namespace pt = pamctl::transport;
using namespace std::chrono_literals;

TEST(TopicNames, NativeAndRos2) {
  EXPECT_EQ(pt::topic_name("rig1", pt::TopicKind::kSensor, pt::Naming::kNative),
            "pamctl/rig1/sensor");
  EXPECT_EQ(pt::topic_name("arm_3", pt::TopicKind::kPressureCommand, pt::Naming::kRos2),
            "rt/pamctl/arm_3/pressure_command");
  EXPECT_EQ(pt::topic_name("r", pt::TopicKind::kLengthEstimate, pt::Naming::kNative),
            "pamctl/r/length_estimate");
  EXPECT_EQ(pt::topic_name("r", pt::TopicKind::kReference, pt::Naming::kNative),
            "pamctl/r/reference");
  EXPECT_EQ(pt::topic_name("r", pt::TopicKind::kStatus, pt::Naming::kRos2), "rt/pamctl/r/status");
  EXPECT_EQ(pt::type_name(pt::TopicKind::kSensor, pt::Naming::kNative),
            "pamctl_msgs::msg::SensorSample");
  EXPECT_EQ(pt::type_name(pt::TopicKind::kSensor, pt::Naming::kRos2),
            "pamctl_msgs::msg::dds_::SensorSample_");
  EXPECT_EQ(pt::type_name(pt::TopicKind::kReference, pt::Naming::kRos2),
            "pamctl_msgs::msg::dds_::LengthReference_");
  EXPECT_EQ(pt::type_name(pt::TopicKind::kStatus, pt::Naming::kNative),
            "pamctl_msgs::msg::NodeStatus");
}

TEST(RigNames, SegmentsJoinedBySlashesNameAMuscle) {
  EXPECT_EQ(pt::topic_name("arm/biceps", pt::TopicKind::kSensor, pt::Naming::kNative),
            "pamctl/arm/biceps/sensor");
  EXPECT_EQ(pt::topic_name("arm/biceps", pt::TopicKind::kSensor, pt::Naming::kRos2),
            "rt/pamctl/arm/biceps/sensor");
  // every name of one segment stays valid
  for (const std::string& ok :
       std::vector<std::string>{"rig1", "r", "arm_3", "_", "0", std::string(64, 'x'), "arm/biceps",
                                "robot2/arm_l/j0/flexor", std::string(64, 'a') + "/" + "b"})
    EXPECT_EQ(pt::rig_name_problem(ok), "") << ok;
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "it is empty"},
      {"/arm", "segment 1 is empty"},
      {"arm/", "segment 2 is empty"},
      {"arm//biceps", "segment 2 is empty"},
      {"arm/bi-ceps", "segment 2 has '-'"},
      {"arm biceps", "segment 1 has ' '"},
      {std::string(65, 'x'), "segment 1 has 65 characters"},
      {"a/b/c/d/e", "it has 5 segments"},
      {std::string(60, 'a') + "/" + std::string(60, 'b'), "it has 121 characters"},
  };
  for (const auto& [name, why] : bad) {
    EXPECT_EQ(pt::rig_name_problem(name), why) << name;
    pt::TransportOptions o;
    o.rig = name;
    try {
      o.validate();
      ADD_FAILURE() << "no error for '" << name << "'";
    } catch (const pamctl::ConfigError& e) {
      EXPECT_EQ(e.field(), "TransportOptions.rig");
      const std::string what = e.what();
      EXPECT_NE(what.find(why), std::string::npos) << what;
      EXPECT_NE(what.find("expected 1 to 4 segments joined by '/'"), std::string::npos) << what;
    }
  }
}

TEST(TransportOptions, ValidateNamesTheField) {
  pt::TransportOptions o;
  EXPECT_NO_THROW(o.validate());
  EXPECT_DOUBLE_EQ(o.deadline_s(), 0.2);
  EXPECT_DOUBLE_EQ(o.lease_s(), 0.4);
  o.rate_hz = 1000.0;
  EXPECT_DOUBLE_EQ(o.lease_s(), 0.1);  // the floor, not 4 ms
  auto expect_field = [](pt::TransportOptions bad, const std::string& field) {
    try {
      bad.validate();
      FAIL() << "no error for " << field;
    } catch (const pamctl::ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  pt::TransportOptions bad;
  bad.rig = "rig//1";
  expect_field(bad, "TransportOptions.rig");
  bad = {};
  bad.rig = "";
  expect_field(bad, "TransportOptions.rig");
  bad = {};
  bad.rate_hz = 0.0;
  expect_field(bad, "TransportOptions.rate_hz");
  bad = {};
  bad.rate_hz = std::nan("");
  expect_field(bad, "TransportOptions.rate_hz");
  bad = {};
  bad.deadline_periods = 0.5;
  expect_field(bad, "TransportOptions.deadline_periods");
  bad = {};
  bad.lease_periods = 1.0;
  expect_field(bad, "TransportOptions.lease_periods");
}

TEST(NodeStatus, MessageIsTruncatedToTheIdlBound) {
  pt::NodeStatus s;
  EXPECT_EQ(s.message(), "");
  s.set_message("rig: vented");
  EXPECT_EQ(s.message(), "rig: vented");
  s.set_message(std::string(300, 'a'));
  EXPECT_EQ(s.message().size(), pt::NodeStatus::kMaxMessage);
}

TEST(InProcessTransport, DeliversToEverySubscriberOfTheSameRigOnly) {
  auto bus = pt::InProcessBus::create();
  pt::TransportOptions a_opt, b_opt;
  b_opt.rig = "other";
  pt::InProcessTransport a(bus, a_opt), b(bus, a_opt), c(bus, b_opt);
  auto pub = a.publisher<pt::SensorSample>();
  auto sub1 = b.subscription<pt::SensorSample>();
  auto sub2 = a.subscription<pt::SensorSample>();
  auto other = c.subscription<pt::SensorSample>();
  EXPECT_EQ(pub->matched_readers(), 2);
  EXPECT_EQ(sub1->health().alive_writers, 1);
  EXPECT_EQ(other->health().alive_writers, 0);
  pt::SensorSample s;
  s.seq = 7;
  s.pressure_kpa = 123.0;
  EXPECT_EQ(pub->publish(s), pamctl::Status::kOk);
  pt::SensorSample got;
  ASSERT_TRUE(sub1->wait(100ms));
  ASSERT_TRUE(sub1->take(got));
  EXPECT_EQ(got.seq, 7u);
  EXPECT_EQ(got.pressure_kpa, 123.0);
  EXPECT_FALSE(sub1->take(got));
  ASSERT_TRUE(sub2->take(got));
  EXPECT_FALSE(other->take(got));
  EXPECT_EQ(sub1->health().received, 1u);
  pub.reset();
  EXPECT_EQ(sub1->health().alive_writers, 0);
}

TEST(InProcessTransport, FullQueueDropsTheOldestAndCountsIt) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport t(bus, {});
  auto pub = t.publisher<pt::PressureCommand>();
  auto sub = t.subscription<pt::PressureCommand>();
  const std::size_t depth = pt::queue_depth(pt::TopicKind::kPressureCommand);
  for (std::size_t i = 0; i < depth + 5; ++i) {
    pt::PressureCommand c;
    c.seq = i;
    pub->publish(c);
  }
  EXPECT_EQ(sub->health().lost, 5u);
  pt::PressureCommand c;
  ASSERT_TRUE(sub->take(c));
  EXPECT_EQ(c.seq, 5u);
  ASSERT_TRUE(sub->take_latest(c));
  EXPECT_EQ(c.seq, depth + 4);
  EXPECT_FALSE(sub->take(c));
}

TEST(InProcessTransport, LateSubscriberSeesTheLastStatusOfEachLivePublisher) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport t(bus, {});
  auto rig = t.publisher<pt::NodeStatus>();
  auto control = t.publisher<pt::NodeStatus>();
  pt::NodeStatus s;
  s.state = pt::NodeState::kRigWaiting;
  rig->publish(s);
  s.state = pt::NodeState::kRigRunning;
  rig->publish(s);
  s.state = pt::NodeState::kControlRunning;
  control->publish(s);
  auto late = t.subscription<pt::NodeStatus>();
  pt::NodeStatus got;
  ASSERT_TRUE(late->take(got));
  EXPECT_EQ(got.state, pt::NodeState::kRigRunning);
  ASSERT_TRUE(late->take(got));
  EXPECT_EQ(got.state, pt::NodeState::kControlRunning);
  EXPECT_FALSE(late->take(got));
  control.reset();  // a dead publisher's status is not replayed
  auto later = t.subscription<pt::NodeStatus>();
  ASSERT_TRUE(later->take(got));
  EXPECT_EQ(got.state, pt::NodeState::kRigRunning);
  EXPECT_FALSE(later->take(got));
  // Streams are volatile: nothing replayed.
  auto sensor_pub = t.publisher<pt::SensorSample>();
  sensor_pub->publish(pt::SensorSample{});
  auto sensor_sub = t.subscription<pt::SensorSample>();
  pt::SensorSample ss;
  EXPECT_FALSE(sensor_sub->take(ss));
}

TEST(InProcessTransport, WaitWakesOnDataFromAnotherThread) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport t(bus, {});
  auto pub = t.publisher<pt::SensorSample>();
  auto sub = t.subscription<pt::SensorSample>();
  EXPECT_FALSE(sub->wait(10ms));
  std::thread th([&] {
    std::this_thread::sleep_for(20ms);
    pub->publish(pt::SensorSample{});
  });
  EXPECT_TRUE(sub->wait(5s));
  th.join();
}
