// The Fast DDS transport between two processes over 127.0.0.1: every message type crosses
// intact, topics separate rigs and naming schemes, the QoS reports peers, SIGTERM deletes the
// participant, and nothing is left in /dev/shm.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/transport.hpp>

#include "child_process.hpp"

namespace pt = pamctl::transport;
using namespace std::chrono_literals;
using pamctl::test::ChildProcess;

namespace {

constexpr int kDomainRelay = 61;
constexpr int kDomainRos2 = 62;
constexpr int kDomainLiveliness = 63;
constexpr int kDomainSeveralRigs = 141;

pt::FastDdsOptions loopback(int domain) {
  pt::FastDdsOptions o;
  o.domain_id = domain;
  o.profile = pt::DdsProfile::kLoopback;
  o.participant_name = "test_transport_fastdds";
  return o;
}

pt::TransportOptions rig(const char* name, pt::Naming naming = pt::Naming::kNative) {
  pt::TransportOptions o;
  o.rig = name;
  o.naming = naming;
  o.rate_hz = 50.0;
  return o;
}

template <class Pred>
bool eventually(Pred p, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return p();
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Publishes on rig "ping", a separate relay process republishes on rig "pong", this process
// checks what comes back: every field of every type, bit for bit.
void relay_roundtrip(int domain, pt::Naming naming) {
  const auto shm_before = pamctl::test::fastdds_shm_files();
  std::vector<std::string> argv = {PAMCTL_PEER_PATH, "relay", std::to_string(domain),
                                   "ping",           "pong",  "50"};
  if (naming == pt::Naming::kRos2) argv.push_back("ros2");
  ChildProcess relay(argv);
  ASSERT_TRUE(relay.wait_line("relay ready", 15s)) << relay.output();
  {
    auto ping = pt::make_fastdds_transport(rig("ping", naming), loopback(domain));
    auto pong = pt::make_fastdds_transport(rig("pong", naming), loopback(domain));
    auto sensor_pub = ping->publisher<pt::SensorSample>();
    auto command_pub = ping->publisher<pt::PressureCommand>();
    auto estimate_pub = ping->publisher<pt::LengthEstimate>();
    auto reference_pub = ping->publisher<pt::LengthReference>();
    auto status_pub = ping->publisher<pt::NodeStatus>();
    auto sensor_sub = pong->subscription<pt::SensorSample>();
    auto command_sub = pong->subscription<pt::PressureCommand>();
    auto estimate_sub = pong->subscription<pt::LengthEstimate>();
    auto reference_sub = pong->subscription<pt::LengthReference>();
    auto status_sub = pong->subscription<pt::NodeStatus>();
    ASSERT_TRUE(eventually(
        [&] {
          return sensor_pub->matched_readers() > 0 && command_pub->matched_readers() > 0 &&
                 estimate_pub->matched_readers() > 0 && reference_pub->matched_readers() > 0 &&
                 status_pub->matched_readers() > 0 && sensor_sub->health().matched_writers > 0 &&
                 status_sub->health().matched_writers > 0 &&
                 command_sub->health().matched_writers > 0 &&
                 estimate_sub->health().matched_writers > 0 &&
                 reference_sub->health().matched_writers > 0;
        },
        15s))
        << "discovery through the relay did not complete\n"
        << relay.output();
    // Discovery of the relay's own readers/writers can trail by a little; the best-effort
    // streams would drop what is sent before.
    std::this_thread::sleep_for(200ms);

    constexpr int kCount = 40;
    for (int i = 0; i < kCount; ++i) {
      pt::SensorSample s;
      s.stamp_ns = 1'700'000'000'000'000'000LL + i;
      s.seq = static_cast<std::uint64_t>(i) + (1ULL << 40);
      s.pressure_kpa = 100.0 + i * 0.125;
      s.fiber = -1.5e-3 * i;
      s.load_n = 2.6;
      s.length_mm = i % 2 ? pamctl::kNotMeasured : 90.0 + i;
      ASSERT_EQ(sensor_pub->publish(s), pamctl::Status::kOk);
      pt::PressureCommand c;
      c.stamp_ns = -i;
      c.seq = static_cast<std::uint64_t>(i);
      c.pressure_kpa = 300.0 - i;
      command_pub->publish(c);
      pt::LengthEstimate e;
      e.stamp_ns = i;
      e.seq = static_cast<std::uint64_t>(i);
      e.length_mm = 95.5 + i;
      e.status = i % 3 ? pamctl::Status::kOk : pamctl::Status::kWarmingUp;
      estimate_pub->publish(e);
      std::this_thread::sleep_for(2ms);
    }
    pt::LengthReference r;
    r.stamp_ns = 42;
    r.length_mm = 93.25;
    reference_pub->publish(r);
    for (int i = 0; i < 3; ++i) {
      pt::NodeStatus st;
      st.stamp_ns = 7 + i;
      st.state = static_cast<pt::NodeState>(2 + i);
      st.set_message("rig: state " + std::to_string(i) + " with \"quotes\" and ümlauts");
      status_pub->publish(st);
    }
    pt::NodeStatus longest;
    longest.set_message(std::string(400, 'x'));  // truncated to 255 characters
    status_pub->publish(longest);

    int sensors = 0, commands = 0, estimates = 0;
    std::vector<pt::NodeStatus> statuses;
    pt::LengthReference got_ref;
    bool have_ref = false;
    const auto end = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < end &&
           (sensors < kCount || commands < kCount || estimates < kCount || !have_ref ||
            statuses.size() < 4)) {
      sensor_sub->wait(20ms);
      pt::SensorSample s;
      while (sensor_sub->take(s)) {
        const int i = static_cast<int>(s.stamp_ns - 1'700'000'000'000'000'000LL);
        ASSERT_GE(i, 0);
        ASSERT_LT(i, kCount);
        EXPECT_EQ(s.seq, static_cast<std::uint64_t>(i) + (1ULL << 40));
        EXPECT_TRUE(same_bits(s.pressure_kpa, 100.0 + i * 0.125));
        EXPECT_TRUE(same_bits(s.fiber, -1.5e-3 * i));
        EXPECT_TRUE(same_bits(s.load_n, 2.6));
        if (i % 2)
          EXPECT_TRUE(std::isnan(s.length_mm));
        else
          EXPECT_TRUE(same_bits(s.length_mm, 90.0 + i));
        ++sensors;
      }
      pt::PressureCommand c;
      while (command_sub->take(c)) {
        EXPECT_EQ(c.stamp_ns, -static_cast<std::int64_t>(c.seq));
        EXPECT_EQ(c.pressure_kpa, 300.0 - static_cast<double>(c.seq));
        ++commands;
      }
      pt::LengthEstimate e;
      while (estimate_sub->take(e)) {
        EXPECT_EQ(e.length_mm, 95.5 + static_cast<double>(e.seq));
        EXPECT_EQ(e.status, e.seq % 3 ? pamctl::Status::kOk : pamctl::Status::kWarmingUp);
        ++estimates;
      }
      if (reference_sub->take(got_ref)) have_ref = true;
      pt::NodeStatus st;
      while (status_sub->take(st)) statuses.push_back(st);
    }
    // Best effort on loopback at this pace loses nothing in practice; allow one drop per
    // stream so a loaded machine does not fail the test for the wrong reason.
    EXPECT_GE(sensors, kCount - 1);
    EXPECT_GE(commands, kCount - 1);
    EXPECT_GE(estimates, kCount - 1);
    ASSERT_TRUE(have_ref);
    EXPECT_EQ(got_ref.stamp_ns, 42);
    EXPECT_EQ(got_ref.length_mm, 93.25);
    ASSERT_EQ(statuses.size(), 4u);  // reliable: all of them, in order
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(statuses[i].stamp_ns, 7 + i);
      EXPECT_EQ(statuses[i].state, static_cast<pt::NodeState>(2 + i));
      EXPECT_EQ(statuses[i].message(),
                "rig: state " + std::to_string(i) + " with \"quotes\" and ümlauts");
    }
    EXPECT_EQ(statuses[3].message(), std::string(255, 'x'));
  }
  relay.signal(SIGTERM);
  const auto code = relay.wait_exit(10s);
  ASSERT_TRUE(code.has_value()) << "relay did not exit after SIGTERM";
  EXPECT_EQ(*code, 0) << relay.output();
  EXPECT_TRUE(relay.wait_line("relay stopped", 2s)) << relay.output();
  EXPECT_EQ(pamctl::test::fastdds_shm_files(), shm_before);
}

}  // namespace

TEST(FastDdsTransport, EveryMessageTypeCrossesTwoProcessesIntact) {
  relay_roundtrip(kDomainRelay, pt::Naming::kNative);
}

TEST(FastDdsTransport, Ros2NamingCrossesAndIsSeparateFromNative) {
  relay_roundtrip(kDomainRos2, pt::Naming::kRos2);
  // Same rig, other naming: a different topic, so nothing crosses.
  auto ros = pt::make_fastdds_transport(rig("solo", pt::Naming::kRos2), loopback(kDomainRos2));
  auto native = pt::make_fastdds_transport(rig("solo"), loopback(kDomainRos2));
  auto pub = ros->publisher<pt::SensorSample>();
  auto sub = native->subscription<pt::SensorSample>();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(pub->matched_readers(), 0);
  pub->publish(pt::SensorSample{});
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(sub->health().received, 0u);
}

TEST(FastDdsTransport, LivelinessReportsAPeerKilledWithSigkill) {
  const auto shm_before = pamctl::test::fastdds_shm_files();
  auto me = pt::make_fastdds_transport(rig("pong"), loopback(kDomainLiveliness));
  auto sub = me->subscription<pt::SensorSample>();
  ChildProcess relay(
      {PAMCTL_PEER_PATH, "relay", std::to_string(kDomainLiveliness), "ping", "pong", "50"});
  ASSERT_TRUE(eventually([&] { return sub->health().alive_writers == 1; }, 15s)) << relay.output();
  EXPECT_EQ(sub->health().matched_writers, 1);
  relay.signal(SIGKILL);
  ASSERT_TRUE(relay.wait_exit(5s).has_value());
  // No sample comes, so the deadline (2 periods = 40 ms) is missed, and the lease (max(4
  // periods, 0.1 s) = 0.1 s) expires: both within a second even on a loaded machine.
  EXPECT_TRUE(eventually([&] { return sub->health().alive_writers == 0; }, 3s));
  EXPECT_EQ(pamctl::test::fastdds_shm_files(), shm_before);
}

// One participant hosting two muscles (make_fastdds_transports): each keeps its own topics, so
// a peer on one muscle's topics reaches that muscle only, both ways; and a rig given twice is
// refused.
TEST(FastDdsTransport, SeveralRigsOnOneParticipantKeepTheirOwnTopics) {
  auto group = pt::make_fastdds_transports({rig("arm/biceps"), rig("arm/triceps")},
                                           loopback(kDomainSeveralRigs));
  ASSERT_EQ(group.size(), 2u);
  EXPECT_EQ(group[0]->options().rig, "arm/biceps");
  EXPECT_EQ(group[1]->options().rig, "arm/triceps");
  auto biceps_in = group[0]->subscription<pt::SensorSample>();
  auto triceps_in = group[1]->subscription<pt::SensorSample>();
  auto triceps_out = group[1]->publisher<pt::PressureCommand>();
  auto peer = pt::make_fastdds_transport(rig("arm/triceps"), loopback(kDomainSeveralRigs));
  auto peer_out = peer->publisher<pt::SensorSample>();
  auto peer_in = peer->subscription<pt::PressureCommand>();
  ASSERT_TRUE(eventually([&] { return peer_out->matched_readers() == 1; }, 10s));
  ASSERT_TRUE(eventually([&] { return triceps_out->matched_readers() == 1; }, 10s));
  pt::SensorSample s{};
  s.seq = 7;
  pt::PressureCommand c{};
  c.seq = 9;
  c.pressure_kpa = 123.0;
  ASSERT_TRUE(eventually(
      [&] {
        peer_out->publish(s);
        triceps_out->publish(c);
        return triceps_in->health().received > 0 && peer_in->health().received > 0;
      },
      5s));
  pt::SensorSample got{};
  ASSERT_TRUE(triceps_in->take(got));
  EXPECT_EQ(got.seq, 7u);
  pt::PressureCommand got_c{};
  ASSERT_TRUE(peer_in->take(got_c));
  EXPECT_EQ(got_c.pressure_kpa, 123.0);
  EXPECT_EQ(biceps_in->health().received, 0u);
  EXPECT_EQ(biceps_in->health().matched_writers, 0);
  try {
    pt::make_fastdds_transports({rig("arm/biceps"), rig("arm/biceps")},
                                loopback(kDomainSeveralRigs));
    ADD_FAILURE() << "a rig given twice was accepted";
  } catch (const pamctl::ConfigError& e) {
    EXPECT_EQ(e.field(), "TransportOptions.rig");
  }
}
