#include <pamctl/sim/joint_protocols.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include <pamctl/command_timing.hpp>

#include "sim_checks.hpp"

namespace pamctl {

using sim_detail::num;

JointProfile joint_command_profile(Pattern p, double duration_s, double rate_hz,
                                   std::uint64_t seed) {
  const std::vector<double> u = command_profile(p, duration_s, rate_hz, seed);
  const std::vector<double> m =
      command_profile(Pattern::kManual, duration_s, rate_hz, seed ^ 0x5DEECE66Dull);
  JointProfile out;
  out.flexor_kpa.resize(u.size());
  out.extensor_kpa.resize(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double diff = (u[k] - 0.5 * kPatternMaxKpa) * (2.0 / 3.0);
    const double mean = 100.0 + m[k] / 3.0;
    out.flexor_kpa[k] = std::clamp(mean + diff, 0.0, kPatternMaxKpa);
    out.extensor_kpa[k] = std::clamp(mean - diff, 0.0, kPatternMaxKpa);
  }
  return out;
}

void JointSimulateOptions::validate() const { validate_fields(*this); }

Dataset simulate_joint_set(ProtocolSet set, const JointSimulateOptions& options,
                           const SimulateProgress& progress) {
  options.validate();
  const std::vector<RunSpec> runs = protocol_runs(set);
  JointSimulator joint(options.params, options.seed);
  const double dt = 1.0 / options.rate_hz;

  const char* const kColumns[] = {"command_kpa", "pressure_kpa", "fiber", "load_n", "length_mm"};
  constexpr std::size_t kPerMuscle = sizeof kColumns / sizeof kColumns[0];
  std::vector<double> time, angle, payload, run_ids;
  std::vector<std::vector<double>> muscle_columns(kJointMuscles * kPerMuscle);
  std::vector<std::string> patterns;
  std::string run_list;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunSpec& spec = runs[i];
    const std::uint64_t pattern_seed =
        options.seed * 0x9E3779B97F4A7C15ull + 0xD1B54A32D192ED03ull * (i + 1);
    const JointProfile cmd = joint_command_profile(spec.pattern, run_duration_s(spec.pattern),
                                                   options.rate_hz, pattern_seed);
    joint.set_load(spec.load_n);
    if (options.rest_s > 0.0) (void)joint.step({0.0, 0.0}, options.rest_s);
    const std::string label = to_string(spec.pattern);
    for (std::size_t k = 0; k < cmd.flexor_kpa.size(); ++k) {
      const JointSample s = joint.step({cmd.flexor_kpa[k], cmd.extensor_kpa[k]}, k == 0 ? 0.0 : dt);
      time.push_back(static_cast<double>(k) / options.rate_hz);
      angle.push_back(s.angle_deg);
      payload.push_back(spec.load_n);
      run_ids.push_back(static_cast<double>(i));
      patterns.push_back(label);
      for (std::size_t mu = 0; mu < kJointMuscles; ++mu) {
        const Sample& m = s.muscle[mu];
        const double values[kPerMuscle] = {m.command_kpa, m.pressure_kpa, m.fiber, m.load_n,
                                           m.length_mm};
        for (std::size_t c = 0; c < kPerMuscle; ++c)
          muscle_columns[mu * kPerMuscle + c].push_back(values[c]);
      }
    }
    if (!run_list.empty()) run_list += ",";
    run_list += label + "@" + num(spec.load_n) + "N";
    if (progress) progress(i + 1, runs.size());
  }
  Dataset data;
  data.set_numeric("time_s", std::move(time));
  data.set_numeric("angle_deg", std::move(angle));
  for (std::size_t mu = 0; mu < kJointMuscles; ++mu)
    for (std::size_t c = 0; c < kPerMuscle; ++c)
      data.set_numeric(std::string(kColumns[c]) + "_" + to_string(static_cast<JointMuscle>(mu)),
                       std::move(muscle_columns[mu * kPerMuscle + c]));
  data.set_numeric("payload_n", std::move(payload));
  data.set_text("pattern", std::move(patterns));
  data.set_numeric("run", std::move(run_ids));
  data.metadata.emplace_back("source", "pamctl JointSimulator");
  data.metadata.emplace_back("rig", "joint");
  data.metadata.emplace_back("set", to_string(set));
  data.metadata.emplace_back("sim_seed", std::to_string(options.seed));
  data.metadata.emplace_back("rate_hz", num(options.rate_hz));
  data.metadata.emplace_back("rest_s", num(options.rest_s));
  data.metadata.emplace_back("runs", run_list);
  mark_command_timing(data.metadata);
  return data;
}

}  // namespace pamctl
