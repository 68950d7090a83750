// Sensor faults reaching the control node (docs/errors.md, "Faults at run time"): NaN and
// infinite values in SensorSample messages. The estimate is published as invalid, the command
// follows the safety policy (held, then vented), and the node's CSV log records every sample
// with its status and still reads back as a rig log.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <pamctl/rig_log.hpp>
#include <pamctl/transport/in_process.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/transport.hpp>

namespace pt = pamctl::transport;

namespace {

constexpr std::int64_t kPeriodNs = 100'000'000;  // 10 Hz

class FixedController final : public pamctl::Controller {
 public:
  pamctl::ControlOutput update(const pamctl::ControlInput&) noexcept override {
    pamctl::ControlOutput out;
    out.command_kpa = 150.0;
    return out;
  }
  void reset(double) noexcept override {}
  std::string_view kind() const noexcept override { return "fixed"; }
};

TEST(ControlNodeFaults, NonFiniteSensorValuesAreFlaggedHeldVentedAndLogged) {
  const std::string log =
      ::testing::TempDir() + "pamctl_node_faults_" + std::to_string(::getpid()) + ".csv";
  auto bus = pt::InProcessBus::create();
  pt::InProcessTransport rig_side(bus, {}), ctl_side(bus, {});
  auto command = rig_side.subscription<pt::PressureCommand>();
  auto estimate = rig_side.subscription<pt::LengthEstimate>();
  pamctl::TruthEstimator est;
  FixedController ctl;
  pt::ControlNodeSettings settings;
  settings.initial_reference_mm = 90.0;
  settings.safety.hold_s = 0.3;
  settings.log_path = log;
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    pt::ControlNode node(ctl_side, est, ctl, settings);
    std::int64_t t = 1'000'000'000;
    pt::SensorSample s;
    s.pressure_kpa = 100.0;
    s.fiber = 2.0;
    s.load_n = 1.2;
    s.length_mm = 95.0;
    pt::PressureCommand c;
    pt::LengthEstimate e;
    double held_kpa = 0.0;
    for (int k = 0; k < 30; ++k) {
      s.seq = static_cast<std::uint64_t>(k);
      s.stamp_ns = t;
      // Samples 10..19 are faulty: the length (the truth estimator's input) is NaN or infinite,
      // and so are other fields.
      const bool faulty = k >= 10 && k < 20;
      s.length_mm = faulty ? (k % 2 ? inf : nan) : 95.0;
      s.fiber = faulty && k % 3 == 0 ? -inf : 2.0;
      node.on_sample(s, t);
      ASSERT_TRUE(estimate->take(e)) << k;
      ASSERT_TRUE(command->take(c)) << k;
      EXPECT_TRUE(std::isfinite(c.pressure_kpa)) << k;
      if (k == 9) held_kpa = c.pressure_kpa;
      if (faulty) {
        EXPECT_EQ(e.status, pamctl::Status::kInvalidInput) << k;
        // Held for hold_s (3 ticks), then vented.
        if (k < 13) {
          EXPECT_EQ(c.pressure_kpa, held_kpa) << k;
        }
        if (k >= 14) {
          EXPECT_EQ(c.pressure_kpa, 0.0) << k;
        }
      } else {
        EXPECT_TRUE(pamctl::is_usable(e.status)) << k;
      }
      t += kPeriodNs;
    }
    EXPECT_GT(c.pressure_kpa, 0.0) << "commanding again after the fault";
    node.stop(t);
  }
  // Every sample is in the log, which reads back (non-finite values as empty fields).
  const pamctl::Dataset d = pamctl::read_rig_log(log, pamctl::RigLogReadOptions{{"time_s"}});
  ASSERT_EQ(d.rows(), 30u);
  const auto& status = d.text("status");
  EXPECT_EQ(status[9], "ok");
  EXPECT_EQ(status[11], "holding");
  EXPECT_EQ(status[16], "vented");
  EXPECT_TRUE(std::isnan(d.numeric("length_mm")[11]));
  EXPECT_TRUE(std::isnan(d.numeric("fiber")[12]));
  EXPECT_EQ(d.numeric("fiber")[13], 2.0);
  std::remove(log.c_str());
}

}  // namespace
