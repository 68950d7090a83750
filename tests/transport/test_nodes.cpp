// The rig and control nodes' logic on the in-process transport, with explicit clocks: the
// state machine of each node (waiting, running, vented / sensor lost, resumed), what they
// publish, and that commands are clamped.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/in_process.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/transport.hpp>

namespace pt = pamctl::transport;

namespace {

constexpr std::int64_t kPeriodNs = 100'000'000;  // 10 Hz

class FixedController final : public pamctl::Controller {
 public:
  double command_kpa = 150.0;
  int resets = 0;
  std::vector<pamctl::ControlInput> inputs;
  pamctl::ControlOutput update(const pamctl::ControlInput& in) noexcept override {
    inputs.push_back(in);
    pamctl::ControlOutput out;
    out.command_kpa = command_kpa;
    return out;
  }
  void reset(double) noexcept override { ++resets; }
  std::string_view kind() const noexcept override { return "fixed"; }
};

// A driver that says when its sample became available (Plant::sample_time_ns()), on the
// test's clock.
class TimedPlant final : public pamctl::Plant {
 public:
  std::int64_t sample_ns = 0;
  void reset(std::uint64_t) override {}
  pamctl::Sample step(double command_kpa, double dt_s) noexcept override {
    time_s_ += dt_s;
    pamctl::Sample s;
    s.time_s = time_s_;
    s.command_kpa = command_kpa;
    s.pressure_kpa = command_kpa;
    s.length_mm = 95.0;
    s.fiber = 2.0;
    s.load_n = 1.2;
    return s;
  }
  void set_load(double) override {}
  void set_load_profile(const pamctl::LoadProfile&) override {}
  double time_s() const noexcept override { return time_s_; }
  std::int64_t sample_time_ns() const noexcept override { return sample_ns; }

 private:
  double time_s_ = 0.0;
};

std::vector<pt::NodeStatus> drain(pt::Subscription<pt::NodeStatus>& s) {
  std::vector<pt::NodeStatus> out;
  pt::NodeStatus st;
  while (s.take(st)) out.push_back(st);
  return out;
}

}  // namespace

TEST(RigNode, AppliesCommandsVentsAfterTheDeadlineAndResumes) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, {}), ctl_side(bus, {});
  pamctl::RigSimulator sim(pamctl::SimulatorParams::paper(), 5);
  auto status = ctl_side.subscription<pt::NodeStatus>();
  auto sensor = ctl_side.subscription<pt::SensorSample>();
  auto command = ctl_side.publisher<pt::PressureCommand>();
  pt::RigNode node(rig_side, sim);
  EXPECT_EQ(node.state(), pt::NodeState::kRigWaiting);

  // A synthetic clock that starts near 0: the node takes min(arrival, now) as a command's
  // time, and real arrivals (steady clock since boot) are later than these.
  std::int64_t t = 1'000'000'000;
  node.tick(t);
  EXPECT_EQ(node.applied_command_kpa(), 0.0);
  pt::SensorSample s;
  ASSERT_TRUE(sensor->take(s));
  EXPECT_EQ(s.seq, 0u);
  EXPECT_TRUE(std::isfinite(s.length_mm));

  // Commands every period: applied, and the muscle shortens under pressure.
  for (int k = 0; k < 30; ++k) {
    pt::PressureCommand c;
    c.seq = static_cast<std::uint64_t>(k);
    c.pressure_kpa = 200.0;
    command->publish(c);
    t += kPeriodNs;
    node.tick(t);
    EXPECT_EQ(node.state(), pt::NodeState::kRigRunning);
    EXPECT_EQ(node.applied_command_kpa(), 200.0);
  }
  pt::SensorSample last;
  while (sensor->take(s)) last = s;
  EXPECT_EQ(last.seq, 30u);
  EXPECT_GT(last.pressure_kpa, 150.0);
  EXPECT_LT(last.length_mm, 95.0);

  // Commands stop. The command taken at the last tick arrived "now" in this test, so the
  // deadline (2 periods) passes at the second tick after it: still running at +1 and +2
  // periods, vented at +3.
  const std::int64_t last_cmd = t;
  t += kPeriodNs;
  node.tick(t);
  t += kPeriodNs;
  node.tick(t);
  EXPECT_EQ(node.state(), pt::NodeState::kRigRunning);
  t += kPeriodNs;
  EXPECT_TRUE(node.tick(t));
  EXPECT_EQ(node.state(), pt::NodeState::kRigVented);
  EXPECT_GT(t - last_cmd, 2 * kPeriodNs);
  EXPECT_EQ(node.applied_command_kpa(), 0.0);
  EXPECT_EQ(node.stats().vent_events, 1u);
  auto statuses = drain(*status);
  ASSERT_GE(statuses.size(), 3u);
  EXPECT_EQ(statuses.back().state, pt::NodeState::kRigVented);
  EXPECT_NE(statuses.back().message().find("no pressure command for"), std::string_view::npos);

  // Vented for a while: pressure falls.
  for (int k = 0; k < 20; ++k) node.tick(t += kPeriodNs);
  while (sensor->take(s)) last = s;
  EXPECT_LT(last.pressure_kpa, 20.0);

  // Commands return.
  pt::PressureCommand c;
  c.pressure_kpa = 120.0;
  command->publish(c);
  EXPECT_TRUE(node.tick(t += kPeriodNs));
  EXPECT_EQ(node.state(), pt::NodeState::kRigRunning);
  EXPECT_EQ(node.applied_command_kpa(), 120.0);
  node.stop(t);
  EXPECT_EQ(drain(*status).back().state, pt::NodeState::kRigStopped);
}

TEST(ControlNode, CommandsEachSampleStopsOnSensorLossAndResumesWithAReset) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, {}), ctl_side(bus, {});
  auto sensor = rig_side.publisher<pt::SensorSample>();
  auto command = rig_side.subscription<pt::PressureCommand>();
  auto estimate = rig_side.subscription<pt::LengthEstimate>();
  auto reference = rig_side.publisher<pt::LengthReference>();
  auto status = rig_side.subscription<pt::NodeStatus>();
  pamctl::TruthEstimator est;
  FixedController ctl;
  ctl.command_kpa = 450.0;  // out of range: must be clamped
  pt::ControlNode node(ctl_side, est, ctl, pt::ControlNodeSettings{});
  EXPECT_EQ(node.state(), pt::NodeState::kControlWaiting);

  // No reference yet: samples are estimated but not commanded.
  std::int64_t t = 5'000'000'000;
  pt::SensorSample s;
  s.stamp_ns = 1'000'000'000'000;
  s.pressure_kpa = 10.0;
  s.length_mm = 99.0;
  s.load_n = 1.2;
  s.fiber = 2.0;
  node.on_sample(s, t);
  pt::PressureCommand c;
  EXPECT_FALSE(command->take(c));
  pt::LengthEstimate e;
  ASSERT_TRUE(estimate->take(e));
  EXPECT_EQ(e.length_mm, 99.0);

  pt::LengthReference r;
  r.length_mm = 90.0;
  reference->publish(r);
  for (int k = 1; k <= 10; ++k) {
    s.seq = static_cast<std::uint64_t>(k);
    s.stamp_ns += kPeriodNs;
    s.length_mm = 99.0 - k;
    node.on_sample(s, t += kPeriodNs);
    ASSERT_TRUE(command->take(c));
    EXPECT_EQ(c.seq, s.seq);
    // The safety policy: clamped to 300 kPa, rate-limited from 0 (2000 kPa/s by default).
    EXPECT_LE(c.pressure_kpa, std::min(300.0, 200.0 * k) + 1e-9);
    if (k >= 2) {
      EXPECT_EQ(c.pressure_kpa, 300.0);
    }
    EXPECT_FALSE(node.check_peer(t + kPeriodNs / 2));
  }
  EXPECT_EQ(node.state(), pt::NodeState::kControlRunning);
  ASSERT_FALSE(ctl.inputs.empty());
  EXPECT_EQ(ctl.inputs.back().reference_mm, 90.0);
  EXPECT_EQ(ctl.inputs.back().length_est_mm, 89.0);
  EXPECT_NEAR(ctl.inputs.back().dt_s, 0.1, 1e-12);
  EXPECT_NEAR(ctl.inputs.back().time_s, 1.0, 1e-12);

  // Samples stop: lost at the deadline, not before.
  EXPECT_FALSE(node.check_peer(t + 2 * kPeriodNs));
  EXPECT_TRUE(node.check_peer(t + 2 * kPeriodNs + 1));
  EXPECT_EQ(node.state(), pt::NodeState::kControlSensorLost);
  EXPECT_EQ(drain(*status).back().state, pt::NodeState::kControlSensorLost);

  // They return after a gap of 4 samples: counted lost, estimator and controller reset.
  const int resets = ctl.resets;
  s.seq = 15;
  s.stamp_ns += 5 * kPeriodNs;
  EXPECT_TRUE(node.on_sample(s, t += 5 * kPeriodNs));
  EXPECT_EQ(node.state(), pt::NodeState::kControlRunning);
  EXPECT_GT(ctl.resets, resets);
  EXPECT_EQ(node.stats().lost, 4u);
  EXPECT_EQ(node.stats().loss_events, 1u);
  EXPECT_NE(drain(*status).back().message().find("resumed"), std::string_view::npos);
}

// The control node measures the rig's period from the samples' stamps and seq, so a rig at
// another rate is seen (issue 17: both nodes used to wait or run on a wrong clock silently).
TEST(ControlNode, SeesARigAtAnotherRate) {
  for (const double rig_hz : {10.0, 50.0, 2.0}) {
    SCOPED_TRACE(rig_hz);
    auto bus = pt::InProcessBus::create();
    pt::InProcessTransport ctl_side(bus, {});  // 10 Hz
    pamctl::TruthEstimator est;
    FixedController ctl;
    pt::ControlNode node(ctl_side, est, ctl, pt::ControlNodeSettings{});
    EXPECT_TRUE(std::isnan(node.stats().sensor_period_s));
    const auto rig_period_ns = static_cast<std::int64_t>(1e9 / rig_hz);
    pt::SensorSample s;
    s.pressure_kpa = 10.0;
    s.length_mm = 95.0;
    s.fiber = 2.0;
    s.load_n = 1.2;
    for (std::uint64_t k = 0; k <= 12; ++k) {
      s.seq = k;
      s.stamp_ns = 1'000'000'000'000 + static_cast<std::int64_t>(k) * rig_period_ns;
      node.on_sample(s, 5'000'000'000 + static_cast<std::int64_t>(k) * kPeriodNs);
      if (k < 10) {
        EXPECT_FALSE(node.rate_mismatch()) << "too few samples to judge, " << k;
      }
    }
    EXPECT_NEAR(node.stats().sensor_period_s, 1.0 / rig_hz, 1e-9);
    EXPECT_EQ(node.rate_mismatch(), rig_hz != 10.0);
  }
}

TEST(ControlNode, RejectsBadSettings) {
  pt::ControlNodeSettings s;
  s.safety.hold_s = -1.0;
  EXPECT_THROW(s.validate(), pamctl::ConfigError);
  s = {};
  s.preroll_s = -1.0;
  EXPECT_THROW(s.validate(), pamctl::ConfigError);
  s = {};
  s.initial_reference_mm = -3.0;
  EXPECT_THROW(s.validate(), pamctl::ConfigError);
  s = {};
  s.log_path = "/nonexistent-dir/log.csv";
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport t(bus, {});
  pamctl::TruthEstimator est;
  FixedController ctl;
  EXPECT_THROW(pt::ControlNode(t, est, ctl, s), pamctl::IoError);
  s = {};
  s.log_metadata = {{"two words", "x"}};
  EXPECT_THROW(s.validate(), pamctl::ConfigError);
  s.log_metadata = {{"command", "a\nb"}};
  EXPECT_THROW(s.validate(), pamctl::ConfigError);
}

// The log starts with the metadata it is given (the tool's provenance) and reads as a rig log.
TEST(ControlNode, LogMetadataComesBeforeTheHeader) {
  const std::string log = ::testing::TempDir() + "pamctl_node_meta_" +
                          std::to_string(reinterpret_cast<std::uintptr_t>(&log)) + ".csv";
  pt::ControlNodeSettings s;
  s.initial_reference_mm = 90.0;
  s.log_path = log;
  s.log_metadata = {{"pamctl_version", "0.1.0"}, {"command", "pamctl node control --log x.csv"}};
  s.validate();
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport t(bus, {});
  pamctl::TruthEstimator est;
  FixedController ctl;
  {
    pt::ControlNode node(t, est, ctl, s);
    pt::SensorSample sample;
    sample.pressure_kpa = 100.0;
    sample.fiber = 2.0;
    sample.load_n = 1.2;
    sample.length_mm = 95.0;
    sample.seq = 1;
    sample.stamp_ns = 1'000'000'000;
    node.on_sample(sample, sample.stamp_ns);
    node.stop(sample.stamp_ns + kPeriodNs);
  }
  const pamctl::Dataset d = pamctl::read_rig_log(log, pamctl::RigLogReadOptions::requiring({}));
  EXPECT_EQ(d.meta("source"), "pamctl node control");
  EXPECT_EQ(d.meta("pamctl_version"), "0.1.0");
  EXPECT_EQ(d.meta("command"), "pamctl node control --log x.csv");
  EXPECT_EQ(d.rows(), 1u);
  std::remove(log.c_str());
}

// Time restarts with every run of samples (after a gap, or when a restarted rig counts from 0
// again); the log's `run` column keeps the file one valid rig log (time increases within each
// run), so read_rig_log reads it back and sees each run (it refused such a log before).
TEST(ControlNode, LogAcrossAGapAndARigRestartReadsBackAsOneRunEach) {
  const std::string log = ::testing::TempDir() + "pamctl_node_runs_" +
                          std::to_string(reinterpret_cast<std::uintptr_t>(&log)) + ".csv";
  pt::ControlNodeSettings s;
  s.initial_reference_mm = 90.0;
  s.log_path = log;
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport t(bus, {});
  pamctl::TruthEstimator est;
  FixedController ctl;
  std::int64_t now = 1'000'000'000;
  {
    pt::ControlNode node(t, est, ctl, s);
    pt::SensorSample sample;
    sample.pressure_kpa = 100.0;
    sample.fiber = 2.0;
    sample.load_n = 1.2;
    sample.length_mm = 95.0;
    const auto feed = [&](std::uint64_t first_seq, int n) {
      for (int k = 0; k < n; ++k) {
        sample.seq = first_seq + static_cast<std::uint64_t>(k);
        sample.stamp_ns = now;
        node.on_sample(sample, now);
        now += kPeriodNs;
      }
    };
    feed(0, 5);                         // run 0: seq 0-4
    now += 10 * kPeriodNs;              // the samples stop ...
    EXPECT_TRUE(node.check_peer(now));  // ... and are reported lost
    feed(15, 4);                        // run 1: they resume at seq 15
    feed(0, 3);                         // run 2: the rig restarted, counting from 0
    node.stop(now);
  }
  const pamctl::Dataset d = pamctl::read_rig_log(log, pamctl::RigLogReadOptions::requiring({}));
  std::remove(log.c_str());
  ASSERT_EQ(d.rows(), 12u);
  const auto runs = d.runs();
  ASSERT_EQ(runs.size(), 3u);
  const std::size_t rows[] = {5, 4, 3};
  for (std::size_t r = 0; r < runs.size(); ++r) {
    EXPECT_EQ(runs[r].run, static_cast<std::int64_t>(r));
    EXPECT_EQ(runs[r].end - runs[r].begin, rows[r]) << "run " << r;
    EXPECT_EQ(d.numeric("time_s")[runs[r].begin], 0.0) << "run " << r;  // time restarts
  }
  EXPECT_EQ(d.column_names().back(), "run");
}

// The rig node's sensor -> command latency (RigStats): from the driver's sample time to the
// command's arrival, which in this test is the tick that takes it (the node takes
// min(arrival, now), and real arrivals are later than this synthetic clock).
TEST(RigNode, MeasuresSensorToCommandLatencyOfCommandsForItsSamples) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, {}), ctl_side(bus, {});
  auto command = ctl_side.publisher<pt::PressureCommand>();
  TimedPlant plant;
  pt::RigNode node(rig_side, plant);
  EXPECT_EQ(node.stats().latency_count, 0u);
  EXPECT_TRUE(std::isnan(node.stats().latency_p50_us));

  // Sample k becomes available `delay` before tick k+1, where its command arrives.
  std::int64_t t = 1'000'000'000;
  const auto tick_with_delay = [&](std::int64_t delay_ns) {
    plant.sample_ns = t + kPeriodNs - delay_ns;
    node.tick(t);
    t += kPeriodNs;
  };
  const auto send = [&](std::uint64_t seq) {
    pt::PressureCommand c;
    c.seq = seq;
    c.pressure_kpa = 100.0;
    command->publish(c);
  };
  // A constant delay is reported exactly.
  constexpr std::int64_t kDelayNs = 250'000;
  for (std::uint64_t k = 0; k < 20; ++k) {
    tick_with_delay(kDelayNs);
    send(k);
  }
  tick_with_delay(kDelayNs);  // takes the command for seq 19
  pt::RigStats st = node.stats();
  EXPECT_EQ(st.latency_count, 20u);
  EXPECT_DOUBLE_EQ(st.latency_p50_us, 250.0);
  EXPECT_DOUBLE_EQ(st.latency_p99_us, 250.0);
  EXPECT_DOUBLE_EQ(st.latency_max_us, 250.0);

  // Commands with a seq the rig did not publish, a second command for an answered sample,
  // and a command for a step that got no new sample are not counted.
  send(5000);                 // no such sample
  tick_with_delay(kDelayNs);  // seq 21
  send(0);                    // answered already
  tick_with_delay(kDelayNs);  // seq 22
  send(22);
  tick_with_delay(kDelayNs);  // seq 23: counted
  send(22);                   // again
  tick_with_delay(kDelayNs);  // seq 24
  st = node.stats();
  EXPECT_EQ(st.latency_count, 21u);
  EXPECT_DOUBLE_EQ(st.latency_max_us, 250.0);
  plant.sample_ns = t - 5'000'000;
  node.tick(t);  // seq 25, its sample 5 ms before the tick
  t += kPeriodNs;
  node.tick(t);  // seq 26, the same sample time: the driver had no new sample
  t += kPeriodNs;
  send(26);
  node.tick(t);  // seq 27
  t += kPeriodNs;
  EXPECT_EQ(node.stats().latency_count, 21u);
  send(25);  // late, but within the window
  node.tick(t);
  st = node.stats();
  EXPECT_EQ(st.latency_count, 22u);
  EXPECT_DOUBLE_EQ(st.latency_max_us, 5000.0 + 3e5);  // three periods after the tick of seq 25
  EXPECT_EQ(node.stats().ticks, 29u);
}

TEST(RigNode, LatencyQuantilesOfSpreadDelays) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, {}), ctl_side(bus, {});
  auto command = ctl_side.publisher<pt::PressureCommand>();
  TimedPlant plant;
  pt::RigNode node(rig_side, plant);
  // Delays of 100 ... 199 us in a shuffled order: quantiles to the histogram's 1.1 %, the
  // maximum exact.
  std::int64_t t = 1'000'000'000;
  for (std::uint64_t k = 0; k <= 100; ++k) {
    const std::int64_t delay_ns = 100'000 + static_cast<std::int64_t>((k * 37) % 100) * 1000;
    plant.sample_ns = t + kPeriodNs - delay_ns;
    node.tick(t);
    t += kPeriodNs;
    pt::PressureCommand c;
    c.seq = k;
    if (k < 100) command->publish(c);
  }
  const pt::RigStats st = node.stats();
  EXPECT_EQ(st.latency_count, 100u);
  EXPECT_NEAR(st.latency_p50_us, 149.0, 149.0 * 0.012);
  EXPECT_NEAR(st.latency_p99_us, 198.0, 198.0 * 0.012);
  EXPECT_DOUBLE_EQ(st.latency_max_us, 199.0);
}

// The simulator does not say when its sample became available: the moment its step returned,
// on the tick's clock.
TEST(RigNode, LatencyOfTheSimulatorStartsWhenItsStepReturned) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, {}), ctl_side(bus, {});
  auto command = ctl_side.publisher<pt::PressureCommand>();
  pamctl::RigSimulator sim(pamctl::SimulatorParams::paper(), 5);
  pt::RigNode node(rig_side, sim);
  std::int64_t t = 1'000'000'000;
  for (std::uint64_t k = 0; k < 10; ++k) {
    node.tick(t);
    t += kPeriodNs;
    pt::PressureCommand c;
    c.seq = k;
    command->publish(c);
  }
  node.tick(t);
  const pt::RigStats st = node.stats();
  EXPECT_EQ(st.latency_count, 10u);
  // A period less the tick's own work up to the end of the step (well under 10 ms).
  EXPECT_LE(st.latency_max_us, 1e5);
  EXPECT_GT(st.latency_p50_us, 0.9e5);
}
