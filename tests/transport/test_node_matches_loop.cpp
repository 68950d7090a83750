// One control step (issue 18): ClosedLoop and the control node run the same ControlStep and
// write their logs with the same tick-log writer, so the same seed and settings give the same
// log, bit for bit. The node runs with a rig node on the in-process transport, both ticked by
// hand on a synthetic clock, so nothing depends on the machine's timing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/loop/closed_loop.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/in_process.hpp>
#include <pamctl/transport/nodes.hpp>

namespace pt = pamctl::transport;

namespace {

constexpr std::uint64_t kSeed = 4;
constexpr double kRateHz = 10.0;
constexpr double kLoadN = 1.9;
constexpr double kPrerollS = 2.0;
// The step reference jumps every 6 s; the run ends inside the hold from 18 s to 24 s, more
// than the preview's 2 s after the last jump, so ClosedLoop's preview (which ends with the
// run) and the node's (which does not know the run's end) hold the same values.
constexpr double kDurationS = 21.0;

pamctl::PidController make_pid() {
  return pamctl::PidController(pamctl::PidGains::simulated_rig(),
                               pamctl::PlantModel::simulated_rig());
}

}  // namespace

TEST(NodeAndLoop, SameSeedSameLogBitForBit) {
  const pamctl::StepReference reference{pamctl::ReferenceSettings{}};

  // The closed loop in process.
  pamctl::RigSimulator loop_sim(pamctl::SimulatorParams::paper(), kSeed);
  pamctl::TruthEstimator loop_estimator;
  pamctl::PidController loop_pid = make_pid();
  pamctl::ClosedLoopSettings cs;
  cs.rate_hz = kRateHz;
  cs.duration_s = kDurationS;
  cs.preroll_s = kPrerollS;
  pamctl::ClosedLoop loop(loop_sim, loop_estimator, loop_pid, reference, cs);
  loop.run(kSeed, pamctl::LoadProfile(kLoadN));
  pamctl::Dataset from_loop = loop.log_dataset();
  ASSERT_EQ(from_loop.rows(), 210u);

  // A rig node and the control node on the in-process transport, ticked in turn.
  const std::string log_path =
      ::testing::TempDir() + "pamctl_node_matches_loop_" + std::to_string(::getpid()) + ".csv";
  pamctl::RigSimulator node_sim(pamctl::SimulatorParams::paper(), kSeed);
  node_sim.set_load_profile(pamctl::LoadProfile(kLoadN));  // as ClosedLoop::reset() does
  node_sim.reset(kSeed);
  pamctl::TruthEstimator node_estimator;
  pamctl::PidController node_pid = make_pid();
  pt::TransportOptions options;
  options.rate_hz = kRateHz;
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, options), ctl_side(bus, options);
  pt::ControlNodeSettings ns;
  ns.preroll_s = kPrerollS;
  ns.log_path = log_path;
  const std::size_t preroll_ticks = 20;
  const std::size_t samples = preroll_ticks + from_loop.rows();
  {
    pt::RigNode rig(rig_side, node_sim);
    pt::ControlNode node(ctl_side, node_estimator, node_pid, ns, &reference);
    auto sensor = ctl_side.subscription<pt::SensorSample>();
    const std::int64_t period_ns = 100'000'000;
    std::int64_t t = 1'000'000'000;
    for (std::size_t k = 0; k < samples; ++k, t += period_ns) {
      rig.tick(t);
      pt::SensorSample m;
      ASSERT_TRUE(sensor->take(m)) << k;
      node.on_sample(m, t);
    }
    node.stop(t);
    rig.stop(t);
    ASSERT_EQ(node.stats().log_rows_dropped, 0u);
  }
  pamctl::Dataset from_node =
      pamctl::read_rig_log(log_path, pamctl::RigLogReadOptions::requiring({}));
  std::remove(log_path.c_str());
  ASSERT_EQ(from_node.rows(), samples);
  EXPECT_EQ(from_node.meta("source"), "pamctl node control");

  // The node logs its pre-roll too, the sample's seq and the run; ClosedLoop counts its samples
  // the same way (TickRecord::seq).
  from_node = from_node.slice(preroll_ticks, samples);
  const auto& seq = from_node.numeric("seq");
  for (std::size_t k = 0; k < from_node.rows(); ++k)
    ASSERT_EQ(seq[k], static_cast<double>(loop.log()[k].seq)) << k;
  const auto& commanded = from_node.numeric("commanded");
  for (double c : commanded) ASSERT_EQ(c, 1.0);
  for (double r : from_node.numeric("run")) ASSERT_EQ(r, 0.0);  // one run, no restart
  ASSERT_TRUE(from_node.remove("seq"));
  ASSERT_TRUE(from_node.remove("commanded"));
  ASSERT_TRUE(from_node.remove("run"));
  // Both logs hold the command each sample was reached under, and say so (command_timing.hpp).
  EXPECT_EQ(from_node.meta("command_timing"), "ending");
  EXPECT_EQ(from_loop.meta("command_timing"), "ending");
  from_node.metadata.clear();
  from_loop.metadata.clear();
  ASSERT_EQ(from_node.column_names(), from_loop.column_names());
  // Every number reads back bit-exactly (rig-log formatter), so equal text is equal bits.
  EXPECT_EQ(pamctl::format_rig_log(from_node), pamctl::format_rig_log(from_loop));
  const auto& t_node = from_node.numeric("time_s");
  const auto& u_node = from_node.numeric("command_kpa");
  const auto& u_loop = from_loop.numeric("command_kpa");
  for (std::size_t k = 0; k < from_node.rows(); ++k) {
    ASSERT_EQ(t_node[k], loop.log()[k].time_s) << k;
    ASSERT_EQ(u_node[k], u_loop[k]) << k;
  }
}
