#pragma once
/// @file
/// An antagonistic joint as loops see it: two pressure commands in (flexor, extensor), each
/// muscle's sensors and the joint's angle out. The joint simulator (pamctl/sim/joint.hpp)
/// implements it; a hardware joint is two rig boards and an encoder behind the same calls.

#include <array>
#include <cstddef>
#include <cstdint>

#include <pamctl/plant.hpp>
#include <pamctl/sample.hpp>

namespace pamctl {

/// The two muscles of a joint, as indices of JointSample::muscle and JointCommand.
enum class JointMuscle : std::size_t {
  kFlexor = 0,    ///< shortening it raises the angle
  kExtensor = 1,  ///< shortening it lowers the angle
};
inline constexpr std::size_t kJointMuscles = 2;
/// "flexor", "extensor": the suffix of the muscle's rig-log columns ("pressure_kpa_flexor").
constexpr const char* to_string(JointMuscle m) noexcept {
  return m == JointMuscle::kFlexor ? "flexor" : "extensor";
}

/// The joint's two commands [kPa], flexor first.
using JointCommand = std::array<double, kJointMuscles>;

/// What the joint's sensors read at the end of a step.
struct JointSample {
  double time_s = 0.0;
  double angle_deg = 0.0;  ///< the encoder
  /// Each muscle's sensors, as a single-muscle rig reads them: command_kpa, pressure_kpa,
  /// fiber, load_n (the force gauge in its cable: the tension), length_mm (its laser).
  std::array<Sample, kJointMuscles> muscle{};
};

/// A joint rig: two E/P regulators, two muscles with their sensors, a link and an encoder.
class JointPlant {
 public:
  virtual ~JointPlant() = default;
  /// Back to the initial state (vented, at rest); `seed` fixes every random element.
  virtual void reset(std::uint64_t seed) = 0;
  /// Applies both commands for `dt_s` seconds and returns the sensors at the end of the step.
  /// Real-time safe: never throws, allocates or prints.
  [[nodiscard]] virtual JointSample step(const JointCommand& command_kpa, double dt_s) noexcept = 0;
  /// A constant payload weight [N] from now on.
  virtual void set_load(double payload_n) = 0;
  /// A payload weight profile over plant time.
  virtual void set_load_profile(const LoadProfile& profile) = 0;
  /// Plant time since reset [s].
  virtual double time_s() const noexcept = 0;
};

}  // namespace pamctl
