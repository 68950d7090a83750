#include <algorithm>
#include <cmath>
#include <pamctl/error.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/names.hpp>
#include <thread>

namespace pamctl {
namespace {

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() > suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The Sample field a standard column name refers to, or nullptr.
double Sample::*sample_field(const std::string& name) {
  if (name == col::kTime) return &Sample::time_s;
  if (name == col::kPressure) return &Sample::pressure_kpa;
  if (name == col::kFiber) return &Sample::fiber;
  if (name == col::kLoad) return &Sample::load_n;
  if (name == col::kLength) return &Sample::length_mm;
  if (name == col::kCommand) return &Sample::command_kpa;
  return nullptr;
}

void check_vector(const std::vector<double>& v, std::size_t n, bool positive,
                  const std::string& file, const std::string& field) {
  if (v.size() != n)
    throw ModelError(
        file, field,
        "expected " + std::to_string(n) + " values, found " + std::to_string(v.size()));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i]) || (positive && !(v[i] > 0.0)))
      throw ModelError(file, field + "[" + std::to_string(i) + "]",
                       std::string("expected a finite") + (positive ? " positive" : "") +
                           " number, found " + std::to_string(v[i]));
  }
}

}  // namespace

std::string unit_from_name(std::string_view name) {
  static const std::pair<const char*, const char*> kUnits[] = {
      {"_mm", "mm"},   {"_kpa", "kPa"}, {"_n", "N"},   {"_s", "s"}, {"_v", "V"},
      {"_deg", "deg"}, {"_c", "degC"},  {"_pa", "Pa"}, {"_m", "m"}, {"_hz", "Hz"}};
  for (const auto& [suffix, unit] : kUnits)
    if (ends_with(name, suffix)) return unit;
  return {};
}

std::string estimate_column_name(std::string_view target) {
  const std::string unit = unit_from_name(target);
  if (unit.empty()) return std::string(target) + "_est";
  const std::size_t cut = target.rfind('_');
  return std::string(target.substr(0, cut)) + "_est" + std::string(target.substr(cut));
}

std::vector<Signal> signals_from_names(const std::vector<std::string>& names) {
  std::vector<Signal> out;
  out.reserve(names.size());
  for (const auto& n : names) out.push_back(Signal{n, unit_from_name(n)});
  return out;
}

void ModelInfo::validate(const std::string& file) const {
  if (inputs.empty()) throw ModelError(file, "inputs", "expected at least one input");
  if (targets.empty()) throw ModelError(file, "targets", "expected at least one target");
  for (std::size_t i = 0; i < inputs.size(); ++i)
    if (inputs[i].name.empty())
      throw ModelError(file, "inputs[" + std::to_string(i) + "].name", "empty name");
  for (std::size_t i = 0; i < targets.size(); ++i)
    if (targets[i].name.empty())
      throw ModelError(file, "targets[" + std::to_string(i) + "].name", "empty name");
  if (lookback < 1 || lookback > 100000)
    throw ModelError(file, "lookback", "expected 1..100000, found " + std::to_string(lookback));
  const Preprocessing& p = preprocessing;
  if (p.filter_window < 1 || p.filter_window > 10000)
    throw ModelError(file, "preprocessing.filter.window",
                     "expected 1..10000, found " + std::to_string(p.filter_window));
  check_vector(p.input_mean, inputs.size(), false, file, "preprocessing.input_mean");
  check_vector(p.input_std, inputs.size(), true, file, "preprocessing.input_std");
  check_vector(p.target_mean, targets.size(), false, file, "preprocessing.target_mean");
  check_vector(p.target_std, targets.size(), true, file, "preprocessing.target_std");
  if (!p.input_min.empty() || !p.input_max.empty()) {
    check_vector(p.input_min, inputs.size(), false, file, "input_range.min");
    check_vector(p.input_max, inputs.size(), false, file, "input_range.max");
    for (std::size_t i = 0; i < inputs.size(); ++i)
      if (!(p.input_min[i] <= p.input_max[i]))
        throw ModelError(file, "input_range.min[" + std::to_string(i) + "]",
                         "expected at most input_range.max[" + std::to_string(i) + "] (" +
                             std::to_string(p.input_max[i]) + "), found " +
                             std::to_string(p.input_min[i]));
  }
  if (!std::isfinite(p.range_margin) || p.range_margin < 0.0)
    throw ModelError(file, "input_range.margin",
                     "expected a finite number >= 0, found " + std::to_string(p.range_margin));
  if (!std::isnan(sample_period_s) && !(sample_period_s > 0.0 && sample_period_s <= 3600.0))
    throw ModelError(file, "sample_period_s",
                     "expected a period > 0 and <= 3600 s (or no field), found " +
                         std::to_string(sample_period_s));
}

void SampleDecimator::reset() noexcept {
  last_s_ = std::numeric_limits<double>::quiet_NaN();
  prev_s_ = std::numeric_limits<double>::quiet_NaN();
  spacing_s_ = 0.0;
}

void SampleDecimator::observe(double time_s) noexcept {
  if (!std::isfinite(time_s)) return;
  spacing_s_ = std::isfinite(prev_s_) && time_s > prev_s_ ? time_s - prev_s_ : 0.0;
  if (std::isfinite(prev_s_) && time_s < prev_s_) last_s_ = std::nan("");  // a new run
  prev_s_ = time_s;
}

bool SampleDecimator::due(double time_s) const noexcept {
  if (!std::isfinite(period_s_) || !std::isfinite(time_s) || !std::isfinite(last_s_)) return true;
  return time_s - last_s_ + 0.5 * spacing_s_ >= period_s_;
}

void SensorCheckSettings::validate() const {
  validate_fields(*this);
  for (const auto& name : frozen_inputs)
    if (name.empty()) throw ConfigError("SensorCheckSettings.frozen_inputs", "empty input name");
}

InputPipeline::InputPipeline(const ModelInfo& info)
    : n_in_(info.inputs.size()),
      lookback_(info.lookback),
      filter_window_(info.preprocessing.filter_window),
      mean_(info.preprocessing.input_mean),
      inv_std_(info.inputs.size()),
      filter_(info.preprocessing.filter_window * info.inputs.size(), 0.0),
      window_(2 * info.lookback * info.inputs.size(), 0.0f) {
  for (std::size_t i = 0; i < n_in_; ++i) inv_std_[i] = 1.0 / info.preprocessing.input_std[i];
}

void InputPipeline::reset() noexcept {
  samples_ = 0;
  filter_pos_ = 0;
  pos_ = 0;
}

bool InputPipeline::push(const double* x) noexcept {
  for (std::size_t i = 0; i < n_in_; ++i)
    if (!std::isfinite(x[i])) return false;
  if (samples_ == 0) {
    // A run starts as if its first sample had always been there (filter and window).
    for (std::size_t k = 0; k < filter_window_; ++k)
      std::copy(x, x + n_in_, filter_.begin() + static_cast<std::ptrdiff_t>(k * n_in_));
    filter_pos_ = 0;
  } else {
    filter_pos_ = (filter_pos_ + 1) % filter_window_;
    std::copy(x, x + n_in_, filter_.begin() + static_cast<std::ptrdiff_t>(filter_pos_ * n_in_));
  }
  // The moving average is summed afresh each time (no running sum drifting over a long run).
  float* row = window_.data() + pos_ * n_in_;
  if (samples_ > 0) {
    pos_ = (pos_ + 1) % lookback_;
    row = window_.data() + pos_ * n_in_;
  }
  for (std::size_t i = 0; i < n_in_; ++i) {
    double sum = 0.0;
    for (std::size_t k = 0; k < filter_window_; ++k) sum += filter_[k * n_in_ + i];
    const double mean = sum / static_cast<double>(filter_window_);
    row[i] = static_cast<float>((mean - mean_[i]) * inv_std_[i]);
  }
  // Each row lives at pos and pos + lookback so that the window is one contiguous block.
  std::copy(row, row + n_in_, window_.data() + (pos_ + lookback_) * n_in_);
  if (samples_ == 0) {
    for (std::size_t k = 0; k < 2 * lookback_; ++k)
      std::copy(row, row + n_in_, window_.data() + k * n_in_);
  }
  ++samples_;
  return true;
}

ModelEstimator::ModelEstimator(ModelInfo info)
    : info_((info.validate(), std::move(info))),
      pipeline_(info_),
      sample_inputs_(info_.inputs.size()),
      out_norm_(info_.targets.size()),
      last_(info_.preprocessing.target_mean) {
  maps_sample_ = true;
  for (const auto& s : info_.inputs) {
    sample_fields_.push_back(sample_field(s.name));
    if (sample_fields_.back() == nullptr) maps_sample_ = false;
  }
  set_sensor_checks(SensorCheckSettings{});
  decimator_ = SampleDecimator(info_.sample_period_s);
}

void ModelEstimator::set_sensor_checks(const SensorCheckSettings& settings) {
  settings.validate();
  const std::size_t n_in = info_.inputs.size();
  std::vector<char> watch(n_in, 0);
  // The default list names inputs a model may not have; a list the user gave must match.
  const bool is_default = settings.frozen_inputs == SensorCheckSettings{}.frozen_inputs;
  for (const auto& name : settings.frozen_inputs) {
    bool found = false;
    for (std::size_t i = 0; i < n_in; ++i)
      if (info_.inputs[i].name == name) watch[i] = 1, found = true;
    if (!found && !is_default) {
      std::string have;
      std::vector<std::string> names;
      for (const auto& s : info_.inputs) {
        have += (have.empty() ? "" : ", ") + s.name;
        names.push_back(s.name);
      }
      throw ConfigError("SensorCheckSettings.frozen_inputs",
                        "'" + name + "' is not an input of this " + info_.kind +
                            " model (its inputs: " + have + ")" + did_you_mean(name, names));
    }
  }
  checks_ = settings;
  range_on_ = settings.check_range && !info_.preprocessing.input_min.empty();
  frozen_watch_ = std::move(watch);
  frozen_value_.assign(n_in, 0.0);
  frozen_since_s_.assign(n_in, std::nan(""));
  frozen_started_ = false;
  clock_s_ = 0.0;
}

bool ModelEstimator::in_range(const double* x) const noexcept {
  if (!range_on_) return true;
  const Preprocessing& p = info_.preprocessing;
  for (std::size_t i = 0; i < p.input_min.size(); ++i)
    if (x[i] < p.input_min[i] || x[i] > p.input_max[i]) return false;
  return true;
}

std::vector<std::string> ModelEstimator::input_names() const {
  std::vector<std::string> out;
  for (const auto& s : info_.inputs) out.push_back(s.name);
  return out;
}

std::vector<std::string> ModelEstimator::target_names() const {
  std::vector<std::string> out;
  for (const auto& s : info_.targets) out.push_back(s.name);
  return out;
}

Estimate ModelEstimator::update(const Sample& sample) noexcept {
  if (!maps_sample_) return Estimate{last_[0], Status::kNotConfigured};
  for (std::size_t i = 0; i < sample_fields_.size(); ++i)
    sample_inputs_[i] = sample.*sample_fields_[i];
  return update_at(sample_inputs_.data(), sample_inputs_.size(), nullptr, sample.time_s);
}

Estimate ModelEstimator::update(const double* inputs, std::size_t n, double* outputs) noexcept {
  return update_at(inputs, n, outputs, kNotMeasured);
}

Estimate ModelEstimator::update_at(const double* inputs, std::size_t n, double* outputs,
                                   double time_s) noexcept {
  const std::size_t n_out = last_.size();
  const std::size_t n_in = info_.inputs.size();
  Status status = Status::kInvalidInput;
  decimator_.observe(time_s);
  bool finite = inputs != nullptr && n == n_in;
  for (std::size_t i = 0; finite && i < n_in; ++i) finite = std::isfinite(inputs[i]);
  if (finite) {
    // The check's clock: the sample's own time where it has one (any rate), else counted
    // periods. A clock that goes back (a new run without reset()) restarts every stretch.
    const double t = std::isfinite(time_s) ? time_s
                     : frozen_started_     ? clock_s_ + checks_.fallback_dt_s
                                           : 0.0;
    frozen_started_ = true;
    clock_s_ = t;
    bool frozen = false;
    if (checks_.frozen_after_s > 0.0) {
      for (std::size_t i = 0; i < n_in; ++i) {
        if (!frozen_watch_[i]) continue;
        if (std::isnan(frozen_since_s_[i]) || t < frozen_since_s_[i] ||
            std::abs(inputs[i] - frozen_value_[i]) > checks_.frozen_resolution) {
          frozen_value_[i] = inputs[i];
          frozen_since_s_[i] = t;
        } else if (t - frozen_since_s_[i] > checks_.frozen_after_s) {
          frozen = true;
        }
      }
    }
    if (!in_range(inputs)) {
      status = Status::kOutOfRange;
    } else if (frozen) {
      status = Status::kSensorFrozen;
    } else if (!decimator_.due(time_s)) {
      status = last_status_;  // between two samples at the model's rate: the estimate holds
    } else if (pipeline_.push(inputs)) {
      decimator_.entered(time_s);
      infer(pipeline_.window(), out_norm_.data());
      const Preprocessing& p = info_.preprocessing;
      for (std::size_t t_out = 0; t_out < n_out; ++t_out)
        last_[t_out] =
            static_cast<double>(out_norm_[t_out]) * p.target_std[t_out] + p.target_mean[t_out];
      status = pipeline_.samples() < pipeline_.warm_up() ? Status::kWarmingUp : Status::kOk;
      last_status_ = status;
    }
  }
  if (outputs != nullptr) std::copy(last_.begin(), last_.end(), outputs);
  return Estimate{last_[0], status};
}

void ModelEstimator::reset() noexcept {
  pipeline_.reset();
  decimator_.reset();
  last_status_ = Status::kWarmingUp;
  std::fill(frozen_since_s_.begin(), frozen_since_s_.end(), std::nan(""));
  frozen_started_ = false;
  clock_s_ = 0.0;
  std::copy(info_.preprocessing.target_mean.begin(), info_.preprocessing.target_mean.end(),
            last_.begin());
}

std::size_t ModelEstimator::rows_out_of_range(const Dataset& data) const {
  if (!range_on_) return 0;
  const std::size_t n_in = info_.inputs.size();
  std::vector<const std::vector<double>*> columns;
  for (const auto& s : info_.inputs) {
    if (!data.has_numeric(s.name))
      throw DataError("", 0, s.name, "the model's input column is missing from the data");
    columns.push_back(&data.numeric(s.name));
  }
  std::vector<double> x(n_in);
  std::size_t count = 0;
  for (std::size_t r = 0; r < data.rows(); ++r) {
    bool finite = true;
    for (std::size_t i = 0; i < n_in; ++i) {
      x[i] = (*columns[i])[r];
      finite = finite && std::isfinite(x[i]);
    }
    count += finite && !in_range(x.data()) ? 1 : 0;
  }
  return count;
}

std::vector<double> ModelEstimator::predict(const Dataset& data) const {
  return predict_targets(data).front();
}

std::vector<std::vector<double>> ModelEstimator::predict_targets(const Dataset& data) const {
  const std::size_t n_in = info_.inputs.size();
  const std::size_t n_out = info_.targets.size();
  const std::size_t window_size = info_.lookback * n_in;
  std::vector<const std::vector<double>*> columns;
  for (const auto& s : info_.inputs) {
    if (!data.has_numeric(s.name))
      throw DataError("", 0, s.name, "the model's input column is missing from the data");
    columns.push_back(&data.numeric(s.name));
  }
  std::vector<std::vector<double>> result(n_out, std::vector<double>(data.rows()));
  const Preprocessing& p = info_.preprocessing;
  const int threads =
      threads_ > 0 ? threads_ : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Windows are built and inferred in chunks to bound memory on long logs.
  constexpr std::size_t kChunk = 4096;
  std::vector<float> windows;
  std::vector<float> out;
  std::vector<std::size_t> chunk_rows;
  std::vector<double> x(n_in);
  InputPipeline pipeline(info_);
  // A log faster than the model's rate is decimated as a stream is (SampleDecimator); a log
  // without time_s is taken row by row.
  const std::vector<double>* time =
      data.has_numeric(col::kTime) ? &data.numeric(col::kTime) : nullptr;
  SampleDecimator decimator(info_.sample_period_s);
  for (const RunRange& run : data.runs()) {
    pipeline.reset();
    decimator.reset();
    std::vector<double> held(p.target_mean);
    std::size_t r = run.begin;
    while (r < run.end) {
      windows.clear();
      chunk_rows.clear();
      std::size_t r_end = r;
      for (; r_end < run.end && chunk_rows.size() < kChunk; ++r_end) {
        for (std::size_t i = 0; i < n_in; ++i) x[i] = (*columns[i])[r_end];
        const double t = time != nullptr ? (*time)[r_end] : kNotMeasured;
        decimator.observe(t);
        // push() refuses a non-finite row, which then leaves the decimator waiting as well.
        if (decimator.due(t) && pipeline.push(x.data())) {
          decimator.entered(t);
          chunk_rows.push_back(r_end);
          windows.insert(windows.end(), pipeline.window(), pipeline.window() + window_size);
        }
      }
      out.assign(chunk_rows.size() * n_out, 0.0f);
      if (!chunk_rows.empty()) infer_batch(windows.data(), chunk_rows.size(), out.data(), threads);
      // Rows whose inputs were not finite, and rows between two at the model's rate, hold the
      // last valid estimate, as update() does.
      // Out-of-range rows are not held here: offline, on recordings from another rig or other
      // loads, the user asks what the model says (the tools warn with rows_out_of_range());
      // holding is the real-time safety policy of update().
      std::size_t k = 0;
      for (std::size_t row = r; row < r_end; ++row) {
        if (k < chunk_rows.size() && chunk_rows[k] == row) {
          for (std::size_t t = 0; t < n_out; ++t)
            held[t] = static_cast<double>(out[k * n_out + t]) * p.target_std[t] + p.target_mean[t];
          ++k;
        }
        for (std::size_t t = 0; t < n_out; ++t) result[t][row] = held[t];
      }
      r = r_end;
    }
  }
  return result;
}

}  // namespace pamctl
