#pragma once
/// @file
/// The paper's protocols on the antagonistic joint (pamctl/sim/joint.hpp): each run drives the
/// pressure difference of the two muscles with one of the paper's patterns while their mean
/// (the co-contraction) wanders on its own, under a payload; simulate_joint_set() records them
/// as one rig log with both muscles' columns and the encoder's angle.

#include <cstddef>
#include <cstdint>

#include <pamctl/dataset.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/sim/joint.hpp>
#include <pamctl/sim/protocols.hpp>

namespace pamctl {

/// The two commands of a joint run at time row k: flexor = mean + diff, extensor = mean -
/// diff, clamped to [0, kPatternMaxKpa], with diff = (u - 150 kPa) * 2/3 from the pattern's
/// command u in [0, 300] kPa and mean = 100 kPa + m / 3 from a manual (hand-turned, smooth
/// random) profile m of its own seed: the difference sweeps +-100 kPa as u sweeps the paper's
/// range, the co-contraction 100-200 kPa.
struct JointProfile {
  std::vector<double> flexor_kpa;
  std::vector<double> extensor_kpa;
};
/// The commands of `p` over duration_s at rate_hz (row k at k / rate_hz); `seed` fixes the
/// pattern (as command_profile()) and the co-contraction profile. ConfigError as
/// command_profile().
JointProfile joint_command_profile(Pattern p, double duration_s, double rate_hz,
                                   std::uint64_t seed);

/// Options of simulate_joint_set().
struct JointSimulateOptions {
  std::uint64_t seed = 1;  ///< fixes noise and the random/manual patterns
  double rate_hz = 10.0;   ///< output sample rate [Hz], (0, internal_rate_hz]
  JointSimulatorParams params = JointSimulatorParams::paper();
  double rest_s = 10.0;  ///< vented rest before each run under the new payload [s], >= 0
  [[nodiscard]] static auto fields() {
    using S = JointSimulateOptions;
    return field_list<S>(
        "JointSimulateOptions", RangeNotation::kInterval,
        field("seed", &S::seed, "", "Fixes noise and random/manual patterns."),
        field("rate_hz", &S::rate_hz, "Hz", "Output sample rate (at most the internal rate).")
            .above(0.0)
            .max([](const S& s) { return s.params.internal_rate_hz; }, nullptr),
        field("params", &S::params, "", "The joint simulator's parameters."),
        field("rest_s", &S::rest_s, "s", "Vented rest before each run.").min(0.0).max(3600.0));
  }
  /// Throws ConfigError naming the field and allowed range.
  void validate() const;
};

/// Every (pattern, load) run of `set` (protocol_runs(set)), the load being the payload's
/// weight [N], recorded one after the other on one joint (vented for rest_s in between, not
/// recorded). Columns: time_s (restarting at 0 each run), angle_deg, then for each muscle M in
/// flexor, extensor: command_kpa_M, pressure_kpa_M, fiber_M, load_n_M (its cable tension),
/// length_mm_M (its laser); payload_n, pattern, run. Metadata as simulate_set()'s, plus
/// rig=joint. Row k's commands are those applied during the interval that ends at row k.
Dataset simulate_joint_set(ProtocolSet set, const JointSimulateOptions& options,
                           const SimulateProgress& progress = {});

}  // namespace pamctl
