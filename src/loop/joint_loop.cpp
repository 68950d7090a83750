#include <pamctl/loop/joint_loop.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/command_timing.hpp>
#include <pamctl/error.hpp>
#include <pamctl/names.hpp>

namespace pamctl {
namespace {

// The built-in references are written for lengths in [20, 200] mm; an angle reference in
// [-60, 60] deg is the same shape offset by this much.
constexpr double kAngleOffset = 100.0;

const char* const kMuscleColumns[] = {"command_kpa", "pressure_kpa", "fiber", "load_n",
                                      "length_mm"};
constexpr int kPerMuscle = 5;
constexpr int kPayloadChannel = 2 * kPerMuscle;
const char* const kReferenceKinds[] = {"sine", "triangle", "step", "random", "smooth-random"};

std::vector<std::string> channel_names() {
  std::vector<std::string> names;
  for (std::size_t m = 0; m < kJointMuscles; ++m)
    for (const char* c : kMuscleColumns)
      names.push_back(std::string(c) + "_" + to_string(static_cast<JointMuscle>(m)));
  names.emplace_back("payload_n");
  return names;
}

double channel(const JointSample& s, int index, double payload_n) noexcept {
  if (index == kPayloadChannel) return payload_n;
  const Sample& m = s.muscle[static_cast<std::size_t>(index / kPerMuscle)];
  switch (index % kPerMuscle) {
    case 0:
      return m.command_kpa;
    case 1:
      return m.pressure_kpa;
    case 2:
      return m.fiber;
    case 3:
      return m.load_n;
    default:
      return m.length_mm;
  }
}

}  // namespace

void JointLoopSettings::validate() const {
  validate_fields(*this);
  const std::vector<std::string> kinds(std::begin(kReferenceKinds), std::end(kReferenceKinds));
  if (std::find(kinds.begin(), kinds.end(), reference) == kinds.end())
    throw ConfigError("JointLoopSettings.reference", "unknown angle reference '" + reference +
                                                         "', expected " + join_names(kinds) +
                                                         did_you_mean(reference, kinds));
  const double ticks = (preroll_s + duration_s) * rate_hz;
  if (!(ticks <= kMaxTicks))
    throw ConfigError(
        "JointLoopSettings.duration_s",
        "expected (preroll_s + duration_s) * rate_hz <= " + fields_detail::number(kMaxTicks) +
            " ticks (the log is kept in memory), found " + fields_detail::number(ticks));
}

std::size_t JointLoop::total_ticks() const noexcept {
  return static_cast<std::size_t>(std::lround(s_.preroll_s * s_.rate_hz)) +
         static_cast<std::size_t>(std::lround(s_.duration_s * s_.rate_hz));
}

JointLoop::JointLoop(JointPlant& plant, Estimator* estimator, JointController& controller,
                     const JointLoopSettings& settings)
    : plant_(plant), estimator_(estimator), controller_(controller), s_(settings) {
  s_.validate();
  ReferenceSettings rs;
  rs.min_mm = s_.min_deg + kAngleOffset;
  rs.max_mm = s_.max_deg + kAngleOffset;
  rs.frequency_hz = s_.frequency_hz;
  rs.hold_s = s_.hold_s;
  rs.seed = s_.reference_seed;
  reference_ = make_reference(s_.reference, rs);
  if (estimator_ != nullptr) {
    const std::vector<std::string> targets = estimator_->target_names();
    if (targets.empty() || targets.front() != "angle_deg")
      throw ConfigError("estimator",
                        "a joint loop needs an estimator of angle_deg (its first "
                        "target), found '" +
                            (targets.empty() ? std::string() : targets.front()) + "'");
    const std::vector<std::string> names = channel_names();
    for (const std::string& in : estimator_->input_names()) {
      const auto it = std::find(names.begin(), names.end(), in);
      if (it == names.end())
        throw ConfigError("estimator", "input '" + in + "' is not a joint channel; expected " +
                                           join_names(names) + did_you_mean(in, names));
      input_index_.push_back(static_cast<int>(it - names.begin()));
    }
  }
}

JointLoopSummary JointLoop::run(std::uint64_t seed, double payload_n,
                                const TickCallback& keep_going) {
  plant_.set_load(payload_n);
  plant_.reset(seed);
  if (estimator_ != nullptr) estimator_->reset();
  controller_.reset({std::nan(""), std::nan("")});
  const double dt = 1.0 / s_.rate_hz;
  const auto preroll = static_cast<std::size_t>(std::lround(s_.preroll_s * s_.rate_hz));
  std::size_t n = total_ticks();

  const std::vector<std::string> names = channel_names();
  std::vector<std::vector<double>> channels(names.size(), std::vector<double>(n));
  std::vector<double> time(n), ref(n), angle(n), est(n), mean_ref(n, s_.mean_pressure_kpa);
  std::vector<std::string> status(n), est_status(n);
  std::vector<double> inputs(input_index_.size());
  const std::size_t n_targets = estimator_ ? estimator_->target_names().size() : 1;
  std::vector<double> outputs(n_targets);

  JointLoopSummary sum;
  double se = 0.0, se_est = 0.0, se_mean = 0.0;
  JointCommand command{0.0, 0.0};
  JointSample sample = plant_.step(command, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    if (keep_going && !keep_going(k, n)) {  // the log keeps the ticks run
      sum.stopped = true;
      n = k;
      for (std::vector<double>* v : {&time, &ref, &angle, &est, &mean_ref}) v->resize(n);
      for (std::vector<double>& c : channels) c.resize(n);
      status.resize(n);
      est_status.resize(n);
      break;
    }
    const double t = static_cast<double>(k) * dt;
    // The angle estimate of this tick's sample.
    double angle_est = sample.angle_deg;
    Status e_status = Status::kOk;
    if (estimator_ != nullptr) {
      for (std::size_t i = 0; i < input_index_.size(); ++i)
        inputs[i] = channel(sample, input_index_[i], payload_n);
      const Estimate e = estimator_->update(inputs.data(), inputs.size(), outputs.data());
      angle_est = e.length_mm;  // the first target: angle_deg
      e_status = e.status;
    }
    JointControlInput in;
    in.time_s = t;
    in.dt_s = dt;
    in.reference_deg = reference_->at(t) - kAngleOffset;
    in.angle_est_deg = angle_est;
    in.mean_pressure_kpa = s_.mean_pressure_kpa;
    in.pressure_kpa = {sample.muscle[0].pressure_kpa, sample.muscle[1].pressure_kpa};
    in.estimate_status = e_status;
    const JointControlOutput out = controller_.update(in);

    // The row: this tick's sample, reached under the previous tick's commands.
    time[k] = t;
    ref[k] = in.reference_deg;
    angle[k] = sample.angle_deg;
    est[k] = angle_est;
    for (std::size_t c = 0; c < names.size(); ++c)
      channels[c][k] = channel(sample, static_cast<int>(c), payload_n);
    status[k] = to_string(out.status);
    est_status[k] = to_string(e_status);
    if (k >= preroll) {
      ++sum.ticks;
      se += std::pow(sample.angle_deg - in.reference_deg, 2);
      se_est += std::pow(angle_est - sample.angle_deg, 2);
      const double mean = 0.5 * (in.pressure_kpa[0] + in.pressure_kpa[1]);
      const double rel =
          s_.mean_pressure_kpa > 0.0 ? (mean - s_.mean_pressure_kpa) / s_.mean_pressure_kpa : 0.0;
      se_mean += rel * rel;
      sum.co_contraction_max_error = std::max(sum.co_contraction_max_error, std::abs(rel));
      if (out.status == Status::kHolding) ++sum.held_ticks;
      if (out.status == Status::kSaturated) ++sum.saturated_ticks;
    }
    command = out.command_kpa;
    sample = plant_.step(command, dt);
  }
  if (sum.ticks > 0) {
    const double m = static_cast<double>(sum.ticks);
    sum.angle_rmse_deg = std::sqrt(se / m);
    sum.estimate_rmse_deg = std::sqrt(se_est / m);
    sum.co_contraction_rms_error = std::sqrt(se_mean / m);
  }

  log_ = Dataset{};
  log_.set_numeric("time_s", std::move(time));
  log_.set_numeric("reference_deg", std::move(ref));
  log_.set_numeric("angle_deg", std::move(angle));
  log_.set_numeric("angle_est_deg", std::move(est));
  log_.set_numeric("mean_pressure_ref_kpa", std::move(mean_ref));
  for (std::size_t c = 0; c < names.size(); ++c) log_.set_numeric(names[c], std::move(channels[c]));
  log_.set_text("status", std::move(status));
  log_.set_text("estimate_status", std::move(est_status));
  log_.metadata.emplace_back("source", "pamctl JointLoop");
  log_.metadata.emplace_back("controller", std::string(controller_.kind()));
  log_.metadata.emplace_back("estimator",
                             estimator_ ? std::string(estimator_->kind()) : std::string("encoder"));
  log_.metadata.emplace_back("reference", s_.reference);
  log_.metadata.emplace_back("rate_hz", fields_detail::number(s_.rate_hz));
  log_.metadata.emplace_back("preroll_s", fields_detail::number(s_.preroll_s));
  log_.metadata.emplace_back("seed", std::to_string(seed));
  mark_command_timing(log_.metadata);
  return sum;
}

}  // namespace pamctl
