#include <pamctl/transport/remote_plant.hpp>

#include <chrono>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl::transport {
namespace {

std::chrono::nanoseconds to_duration(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(s * 1e9)));
}

}  // namespace

RemotePlant::RemotePlant(Transport& transport, const RemotePlantSettings& settings)
    : transport_(transport),
      settings_(settings),
      period_s_(transport.options().period_s()),
      command_pub_(transport.publisher<PressureCommand>()),
      sensor_sub_(transport.subscription<SensorSample>()) {
  settings_.validate();
}

RemotePlant::~RemotePlant() = default;

void RemotePlant::reset(std::uint64_t) {
  stats_ = {};
  have_sample_ = false;
  lost_ = false;
  time_s_ = 0.0;
  SensorSample m;
  while (sensor_sub_->take(m)) {
  }
  const auto deadline = std::chrono::steady_clock::now() + to_duration(settings_.connect_timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    (void)sensor_sub_->wait(deadline - std::chrono::steady_clock::now());
    if (sensor_sub_->take_latest(m)) {
      first_seq_ = last_seq_ = m.seq;
      have_sample_ = true;
      return;
    }
  }
  throw Error("no sample from rig node '" + transport_.options().rig + "' on " +
              std::string(transport_.kind()) + " within " +
              std::to_string(settings_.connect_timeout_s) + " s: start it (pamctl node rig --rig " +
              transport_.options().rig + ") with the same --rate-hz, domain and naming");
}

bool RemotePlant::take_next(Sample& out) noexcept {
  SensorSample m;
  bool got = false;
  while (sensor_sub_->take(m)) {
    if (m.seq <= last_seq_ && have_sample_) continue;  // a repeat or a rig restart's old seq
    got = true;
    if (m.seq > last_seq_ + 1) stats_.skipped += m.seq - last_seq_ - 1;
    last_seq_ = m.seq;
    out = to_sample(m, static_cast<double>(m.seq - first_seq_) * period_s_);
  }
  if (got) ++stats_.samples;
  return got;
}

Sample RemotePlant::step(double command_kpa, double) noexcept {
  ++stats_.steps;
  PressureCommand cmd;
  cmd.stamp_ns = now_stamp_ns();
  cmd.seq = last_seq_;
  cmd.pressure_kpa = command_kpa;
  if (command_pub_->publish(cmd) != Status::kOk) ++stats_.publish_failures;

  Sample s;
  const auto deadline =
      std::chrono::steady_clock::now() + to_duration(settings_.sample_timeout_periods * period_s_);
  bool got = take_next(s);
  while (!got) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) break;
    (void)sensor_sub_->wait(deadline - now);
    got = take_next(s);
  }
  if (got) {
    lost_ = sensor_sub_->health().alive_writers == 0;
    time_s_ = s.time_s;
  } else {
    ++stats_.timeouts;
    if (!lost_) ++fault_events_;
    lost_ = true;
    time_s_ += period_s_;
    s = Sample{};
    s.time_s = time_s_;
  }
  s.command_kpa = command_kpa;
  return s;
}

// The load is the rig's own; the samples report it.
void RemotePlant::set_load(double) {}

void RemotePlant::set_load_profile(const LoadProfile&) {}

PlantHealth RemotePlant::health() const noexcept {
  PlantHealth h;
  h.ok = !lost_;
  h.reason = lost_ ? "no sample from the rig node" : "";
  h.faults = fault_events_;
  return h;
}

}  // namespace pamctl::transport
