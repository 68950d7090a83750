#pragma once
/// @file
/// Controllers of an antagonistic joint (pamctl/sim/joint.hpp): two pressure commands, a
/// flexor's and an extensor's, for a wanted angle and a wanted co-contraction (the mean of the
/// two pressures, which sets the joint's stiffness). The single-muscle Controller
/// (controller.hpp) is unchanged; a joint controller is a controller of a vector of commands.
/// The PID baseline here is what a model-based joint controller must beat.

#include <array>
#include <cstddef>
#include <string_view>

#include <pamctl/controllers/controller.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// The joint's two commands [kPa], flexor first (as pamctl::JointCommand).
using JointPressures = std::array<double, 2>;

/// What a joint controller sees at one tick.
struct JointControlInput {
  double time_s = 0.0;                   ///< loop time [s]
  double dt_s = 0.01;                    ///< time since the previous tick [s]
  double reference_deg = 0.0;            ///< wanted angle [deg]
  double angle_est_deg = 0.0;            ///< estimated (or measured) angle [deg]
  double mean_pressure_kpa = 150.0;      ///< wanted co-contraction: (flexor + extensor) / 2 [kPa]
  JointPressures pressure_kpa{};         ///< measured pressures, flexor first [kPa]
  Status estimate_status = Status::kOk;  ///< status of the angle estimate
};

/// What a joint controller commands at one tick.
struct JointControlOutput {
  JointPressures command_kpa{};  ///< flexor, extensor [kPa]
  Status status = Status::kOk;
  double solve_ms = 0.0;  ///< time spent computing the commands [ms] (0 for PID)
};

/// A controller of an antagonistic joint. Raising the flexor's pressure over the extensor's
/// raises the angle.
class JointController {
 public:
  virtual ~JointController() = default;
  /// One tick. Real-time safe: never throws, allocates or prints.
  [[nodiscard]] virtual JointControlOutput update(const JointControlInput& in) noexcept = 0;
  /// Forgets history; the next commands start from `initial_kpa` (bumpless transfer). NaN
  /// entries: a cold start. Real-time safe.
  virtual void reset(const JointPressures& initial_kpa) noexcept = 0;
  /// "joint-pid", ...
  virtual std::string_view kind() const noexcept = 0;
};

/// Gains and limits of the joint PID baseline.
struct JointPidGains {
  double kp_kpa_per_deg = 12.0;       ///< pressure difference per degree of error
  double ki_kpa_per_deg_s = 100.0;    ///< integral gain
  double kd_kpa_s_per_deg = 1.2;      ///< derivative gain, on the filtered measured angle
  double derivative_filter_s = 0.05;  ///< first-order filter of the derivative [s]
  double min_kpa = 0.0;               ///< lowest command [kPa]
  double max_kpa = kMaxCommandKpa;    ///< highest command [kPa]

  /// Tuned on the simulated joint (JointSimulatorParams::paper(), 100 Hz, 1 N payload,
  /// 150 kPa co-contraction): docs/controllers.md, "The antagonistic joint".
  static JointPidGains simulated_joint() { return JointPidGains{}; }

  [[nodiscard]] static auto fields() {
    using S = JointPidGains;
    return field_list<S>(
        "JointPidGains", RangeNotation::kInterval,
        field("kp_kpa_per_deg", &S::kp_kpa_per_deg, "kPa/deg", "proportional gain")
            .min(0)
            .max(1000),
        field("ki_kpa_per_deg_s", &S::ki_kpa_per_deg_s, "kPa/(deg s)", "integral gain")
            .min(0)
            .max(10000),
        field("kd_kpa_s_per_deg", &S::kd_kpa_s_per_deg, "kPa s/deg", "derivative gain")
            .min(0)
            .max(100),
        field("derivative_filter_s", &S::derivative_filter_s, "s", "derivative filter")
            .min(0)
            .max(10),
        field("min_kpa", &S::min_kpa, "kPa", "lowest command").min(0).max(kMaxCommandKpa),
        field("max_kpa", &S::max_kpa, "kPa", "highest command")
            .above([](const S& s) { return s.min_kpa; }, "min_kpa")
            .max(kMaxCommandKpa));
  }
  /// Throws ConfigError("JointPidGains.<field>", the range).
  void validate() const { validate_fields(*this); }
};

/// The joint PID baseline: a PID on the angle error gives the pressure difference d
/// (derivative on the measured angle, no kick on reference steps); the commands are
/// mean + d / 2 and mean - d / 2, with `mean` the wanted co-contraction. When a command would
/// leave [min_kpa, max_kpa] the pair shifts together, keeping the difference and giving up
/// co-contraction; a difference wider than the range saturates (status kSaturated), and the
/// integral then stops growing in that direction (conditional integration). An unusable
/// estimate holds the last commands (status kHolding) and freezes the integral.
class JointPidController final : public JointController {
 public:
  /// Throws ConfigError for gains out of range.
  explicit JointPidController(const JointPidGains& gains = JointPidGains::simulated_joint());
  [[nodiscard]] JointControlOutput update(const JointControlInput& in) noexcept override;
  void reset(const JointPressures& initial_kpa) noexcept override;
  std::string_view kind() const noexcept override { return "joint-pid"; }
  const JointPidGains& gains() const noexcept { return g_; }

 private:
  JointPidGains g_;
  double integral_kpa_ = 0.0;
  double last_angle_deg_ = 0.0;
  double derivative_deg_s_ = 0.0;
  bool have_last_ = false;
  JointPressures last_kpa_{0.0, 0.0};
};

}  // namespace pamctl
