// RemotePlant: a rig node on the transport as a Plant (`pamctl track --rig dds:NAME`). The rig
// node runs in its own thread at its own pace, as `pamctl node rig` does; the plant follows it
// sample by sample, reports a silent rig, and closes the same loop as the simulator.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/in_process.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/remote_plant.hpp>

namespace pt = pamctl::transport;

namespace {

constexpr double kRateHz = 50.0;

pt::TransportOptions options() {
  pt::TransportOptions o;
  o.rate_hz = kRateHz;
  return o;
}

// A rig node with the simulator behind it, run by its own thread until stopped.
class RigThread {
 public:
  RigThread(std::shared_ptr<pt::InProcessBus> bus, std::uint64_t seed, double load_n)
      : transport_(std::move(bus), options()), sim_(pamctl::SimulatorParams::paper(), seed) {
    sim_.set_load(load_n);
    node_ = std::make_unique<pt::RigNode>(transport_, sim_);
    thread_ = std::thread([this] { node_->run(stop_, nullptr); });
  }
  ~RigThread() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  const pt::RigNode& node() const { return *node_; }

 private:
  pt::InProcessTransport transport_;
  pamctl::RigSimulator sim_;
  std::unique_ptr<pt::RigNode> node_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

TEST(RemotePlant, FollowsTheRigNodeSampleBySampleAndAppliesItsCommands) {
  auto bus = pt::InProcessBus::create();
  RigThread rig(bus, 3, 1.7);
  pt::InProcessTransport side(bus, options());
  pt::RemotePlant plant(side);
  plant.reset(0);
  const double period_s = 1.0 / kRateHz;
  double last_time_s = plant.time_s();
  double pressure_kpa = 0.0;
  for (int k = 0; k < 60; ++k) {
    const pamctl::Sample s = plant.step(120.0, period_s);
    ASSERT_TRUE(plant.health().ok) << "step " << k;
    EXPECT_EQ(s.command_kpa, 120.0);
    EXPECT_NEAR(s.time_s - last_time_s, period_s, 1e-9) << "one rig period per step, step " << k;
    EXPECT_TRUE(std::isfinite(s.length_mm) && std::isfinite(s.fiber));
    EXPECT_NEAR(s.load_n, 1.7, 0.2);  // the rig's own load, as measured
    last_time_s = s.time_s;
    pressure_kpa = s.pressure_kpa;
  }
  EXPECT_GT(pressure_kpa, 100.0) << "the rig applied the commands";
  EXPECT_EQ(plant.stats().steps, 60u);
  EXPECT_EQ(plant.stats().samples, 60u);
  EXPECT_EQ(plant.stats().timeouts, 0u);
  EXPECT_EQ(rig.node().state(), pt::NodeState::kRigRunning);
}

TEST(RemotePlant, ASilentRigGivesNothingMeasuredAndAFaultUntilItIsBack) {
  auto bus = pt::InProcessBus::create();
  auto rig = std::make_unique<RigThread>(bus, 4, 1.2);
  pt::InProcessTransport side(bus, options());
  pt::RemotePlantSettings settings;
  settings.sample_timeout_periods = 2.0;
  pt::RemotePlant plant(side, settings);
  plant.reset(0);
  const double period_s = 1.0 / kRateHz;
  for (int k = 0; k < 5; ++k) (void)plant.step(50.0, period_s);
  ASSERT_TRUE(plant.health().ok);
  rig.reset();  // the rig node goes away
  pamctl::Sample s;
  for (int k = 0; k < 3; ++k) s = plant.step(50.0, period_s);
  EXPECT_FALSE(plant.health().ok);
  EXPECT_STREQ(plant.health().reason, "no sample from the rig node");
  EXPECT_EQ(plant.health().faults, 1u) << "one fault event for one silence";
  EXPECT_TRUE(std::isnan(s.pressure_kpa) && std::isnan(s.fiber) && std::isnan(s.length_mm));
  EXPECT_EQ(s.command_kpa, 50.0);
  EXPECT_EQ(plant.stats().timeouts, 3u);

  RigThread back(bus, 5, 1.2);  // a rig node again (new run: its seq starts over)
  plant.reset(0);
  (void)plant.step(50.0, period_s);
  EXPECT_TRUE(plant.health().ok);
}

TEST(RemotePlant, ResetWithoutARigNodeSaysWhichRigAndWhatToStart) {
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport side(bus, options());
  pt::RemotePlantSettings settings;
  settings.connect_timeout_s = 0.2;
  pt::RemotePlant plant(side, settings);
  try {
    plant.reset(0);
    FAIL() << "no rig node, yet reset() returned";
  } catch (const pamctl::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("rig node 'rig1'"), std::string::npos) << m;
    EXPECT_NE(m.find("pamctl node rig --rig rig1"), std::string::npos) << m;
  }
  settings.connect_timeout_s = 0.0;
  EXPECT_THROW(pt::RemotePlant(side, settings), pamctl::ConfigError);
}

// The loop of `pamctl track --rig dds:NAME`: the same controller, estimator and reference on
// the rig node as on the simulator in process track alike (the remote loop can only lose a
// tick to scheduling, which the bound leaves room for).
TEST(RemotePlant, ClosesTheSameLoopAsTheSimulator) {
  const auto run = [](pamctl::Plant& plant) {
    pamctl::TruthEstimator truth;
    pamctl::PidController pid(pamctl::PidGains::simulated_rig(),
                              pamctl::PlantModel::simulated_rig());
    const std::unique_ptr<pamctl::ReferenceSource> ref = pamctl::make_reference("triangle");
    pamctl::ClosedLoopSettings cs;
    cs.rate_hz = kRateHz;
    cs.duration_s = 8.0;
    cs.preroll_s = 1.0;
    pamctl::ClosedLoop loop(plant, truth, pid, *ref, cs);
    return loop.run(6, pamctl::LoadProfile(1.7));
  };
  pamctl::RigSimulator local(pamctl::SimulatorParams::paper(), 6);
  local.set_load(1.7);
  const pamctl::LoopSummary here = run(local);

  auto bus = pt::InProcessBus::create();
  RigThread rig(bus, 6, 1.7);
  pt::InProcessTransport side(bus, options());
  // Every step waits for its sample: on a loaded machine (or under TSan) a sample can come
  // more than the default 3 periods late, which is a timeout tick, not a different loop.
  pt::RemotePlantSettings settings;
  settings.sample_timeout_periods = 25.0;
  pt::RemotePlant remote(side, settings);
  const pamctl::LoopSummary there = run(remote);
  EXPECT_EQ(remote.stats().timeouts, 0u);
  ASSERT_TRUE(std::isfinite(there.tracking_rmse_mm));
  EXPECT_LT(std::abs(there.tracking_rmse_mm - here.tracking_rmse_mm),
            0.25 * here.tracking_rmse_mm + 0.05)
      << "remote " << there.tracking_rmse_mm << " mm, in process " << here.tracking_rmse_mm;
}
