#include <pamctl/transport/nodes.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/loop/tick_log.hpp>

#include "message_queue.hpp"

namespace pamctl::transport {
namespace {

using detail::steady_now_ns;

constexpr std::int64_t kNsPerS = 1'000'000'000;

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void print_state_line(std::FILE* out, const char* node, const NodeStatus& s) {
  if (!out) return;
  std::fprintf(out, "%s: %s: %.*s\n", node, to_string(s.state),
               static_cast<int>(s.message().size()), s.message().data());
  std::fflush(out);
}

// Sets state, stamp and text of a node's status and publishes it (both nodes' set_state).
void publish_state(NodeStatus& st, Publisher<NodeStatus>& pub, NodeState s, std::int64_t stamp_ns,
                   const char* fmt, va_list args) noexcept {
  st.state = s;
  st.stamp_ns = stamp_ns;
  std::vsnprintf(st.text.data(), st.text.size(), fmt, args);
  pub.publish(st);
}

// Sleeps until steady time `t_ns` or until `stop` is set (checked every 50 ms).
void sleep_until_ns(std::int64_t t_ns, const std::atomic<bool>& stop) {
  for (;;) {
    const std::int64_t now = steady_now_ns();
    if (now >= t_ns || stop.load()) return;
    const std::int64_t step = std::min<std::int64_t>(t_ns - now, 50'000'000);
    std::this_thread::sleep_for(std::chrono::nanoseconds(step));
  }
}

// The rig node's last line: its counters and the command latency.
void print_rig_summary(std::FILE* out, const RigStats& st, const std::string& rig) {
  std::fprintf(
      out,
      "rig: summary: ticks=%llu commands=%llu vent_events=%llu overruns=%llu "
      "publish_failures=%llu latency_count=%llu latency_p50_us=%.1f "
      "latency_p99_us=%.1f latency_max_us=%.1f rig=%s\n",
      static_cast<unsigned long long>(st.ticks), static_cast<unsigned long long>(st.commands),
      static_cast<unsigned long long>(st.vent_events), static_cast<unsigned long long>(st.overruns),
      static_cast<unsigned long long>(st.publish_failures),
      static_cast<unsigned long long>(st.latency_count), st.latency_p50_us, st.latency_p99_us,
      st.latency_max_us, rig.c_str());
  std::fflush(out);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Rig node

RigNode::RigNode(Transport& transport, Plant& plant)
    : transport_(transport),
      plant_(plant),
      period_s_(transport.options().period_s()),
      deadline_ns_(to_ns(transport.options().deadline_s())),
      sensor_pub_(transport.publisher<SensorSample>()),
      status_pub_(transport.publisher<NodeStatus>()),
      command_sub_(transport.subscription<PressureCommand>()) {
  set_state(NodeState::kRigWaiting, now_stamp_ns(),
            "rig %s: up at %.6g Hz, no pressure command yet: regulator at 0 kPa",
            transport.options().rig.c_str(), transport.options().rate_hz);
}

RigNode::~RigNode() = default;

void RigNode::set_state(NodeState s, std::int64_t stamp_ns, const char* fmt, ...) noexcept {
  va_list args;
  va_start(args, fmt);
  publish_state(status_, *status_pub_, s, stamp_ns, fmt, args);
  va_end(args);
}

RigStats RigNode::stats() const noexcept {
  RigStats s = stats_;
  s.latency_count = latency_.count();
  if (s.latency_count > 0) {
    s.latency_p50_us = latency_.quantile_ns(0.50) * 1e-3;
    s.latency_p99_us = latency_.quantile_ns(0.99) * 1e-3;
    s.latency_max_us = static_cast<double>(latency_.max_ns()) * 1e-3;
  }
  return s;
}

void RigNode::note_sample_time(std::uint64_t seq, std::int64_t now_ns,
                               std::int64_t entry_ns) noexcept {
  SampleTime& slot = sample_times_[seq % kLatencyWindow];
  slot.seq = seq;
  const std::int64_t driver_ns = plant_.sample_time_ns();
  if (driver_ns == 0) {  // not known: the moment step() returned, on the tick's clock
    slot.ns = now_ns + (steady_now_ns() - entry_ns);
    slot.valid = true;
  } else {  // a step that got no new sample (the same time again) has no latency
    slot.ns = driver_ns;
    slot.valid = driver_ns != last_driver_ns_;
    last_driver_ns_ = driver_ns;
  }
}

void RigNode::note_command(std::uint64_t seq, std::int64_t arrival_ns) noexcept {
  SampleTime& slot = sample_times_[seq % kLatencyWindow];
  if (!slot.valid || slot.seq != seq) return;
  slot.valid = false;  // one latency per sample, whatever the commands repeating its seq
  latency_.record(arrival_ns - slot.ns);
}

void RigNode::take_command(const StreamHealth& h, std::int64_t now_ns) noexcept {
  PressureCommand cmd;
  if (command_sub_->take_latest(cmd)) {
    ++stats_.commands;
    // The arrival time, not this tick's: a command that came just after the previous tick
    // has already aged most of a period.
    last_command_ns_ = h.last_receive_ns != 0 ? std::min(h.last_receive_ns, now_ns) : now_ns;
    command_kpa_ = std::isfinite(cmd.pressure_kpa) ? cmd.pressure_kpa : 0.0;
    // The arrival time is the taken command's only if none arrived between health() and
    // take_latest(); otherwise it is not known exactly and the latency is not counted.
    if (command_sub_->health().received == h.received) note_command(cmd.seq, last_command_ns_);
  }
  if (h.alive_writers > 0) had_writer_ = true;
  stats_.incompatible_publishers = h.incompatible;
}

void RigNode::update_state(const StreamHealth& h, std::int64_t now_ns) noexcept {
  const NodeState before = status_.state;
  const char* rig = transport_.options().rig.c_str();
  // A hardware plant whose board failed (Plant::health() after the last step): vent, say why,
  // and keep stepping at 0 kPa (below) so that the driver sees the board come back.
  const PlantHealth health = plant_.health();
  // A controller whose liveliness lapsed is gone even if its last command is recent.
  const bool writer_lost = had_writer_ && h.alive_writers == 0;
  const bool fresh =
      last_command_ns_ != 0 && now_ns - last_command_ns_ <= deadline_ns_ && !writer_lost;
  const bool back = before == NodeState::kRigFault;  // the hardware is healthy again
  if (!health.ok) {
    if (before != NodeState::kRigFault) {
      ++stats_.fault_events;
      set_state(NodeState::kRigFault, now_stamp_ns(), "rig %s: hardware fault: %s: vented to 0 kPa",
                rig, health.reason);
    }
  } else if (fresh) {
    if (before != NodeState::kRigRunning)
      set_state(NodeState::kRigRunning, now_stamp_ns(),
                "rig %s: %spressure commands arriving: applying them", rig,
                back ? "hardware back: " : "");
  } else if (back) {
    set_state(NodeState::kRigWaiting, now_stamp_ns(),
              "rig %s: hardware back: waiting for pressure commands", rig);
  } else if (before == NodeState::kRigRunning) {
    ++stats_.vent_events;
    const double silent_s = static_cast<double>(now_ns - last_command_ns_) * 1e-9;
    set_state(NodeState::kRigVented, now_stamp_ns(),
              "rig %s: no pressure command for %.3f s (deadline %.3f s)%s: vented to 0 kPa", rig,
              silent_s, static_cast<double>(deadline_ns_) * 1e-9,
              writer_lost ? " and the controller's liveliness is lost" : "");
  }
}

bool RigNode::tick(std::int64_t now_ns) noexcept {
  const std::int64_t entry_ns = steady_now_ns();
  const StreamHealth h = command_sub_->health();
  take_command(h, now_ns);
  const NodeState before = status_.state;
  update_state(h, now_ns);
  applied_kpa_ = status_.state == NodeState::kRigRunning ? command_kpa_ : 0.0;
  const Sample s = plant_.step(applied_kpa_, period_s_);
  note_sample_time(seq_, now_ns, entry_ns);
  ++stats_.ticks;
  if (sensor_pub_->publish(to_message(s, seq_++, now_stamp_ns())) != Status::kOk)
    ++stats_.publish_failures;
  return status_.state != before;
}

void RigNode::stop(std::int64_t) noexcept {
  applied_kpa_ = 0.0;
  (void)plant_.step(0.0, 0.0);  // the vent command; no sample is published after stop
  set_state(NodeState::kRigStopped, now_stamp_ns(),
            "rig %s: stopping: vented to 0 kPa after %llu ticks", transport_.options().rig.c_str(),
            static_cast<unsigned long long>(stats_.ticks));
}

void RigNode::wait_for_command(std::int64_t until_ns, const std::atomic<bool>& stop) noexcept {
  // wait() also returns on peer events: wait again for the rest, in slices to see `stop`.
  for (;;) {
    const std::int64_t left = until_ns - steady_now_ns();
    if (left <= 0 || stop.load()) return;
    if (command_sub_->wait(std::chrono::nanoseconds(std::min<std::int64_t>(left, 50'000'000))))
      return;
  }
}

void RigNode::run(const std::atomic<bool>& stop_flag, std::FILE* out, double duration_s) {
  print_state_line(out, "rig", status_);
  const std::int64_t period_ns = to_ns(period_s_);
  const std::int64_t start = steady_now_ns();
  const std::int64_t end = duration_s > 0.0 ? start + to_ns(duration_s) : INT64_MAX;
  std::int64_t next = start;
  bool warned_incompatible = false;
  // A plant paced by its hardware (a sensor board: step() returns the board's next sample)
  // sets the rate itself: sleeping a period on top would make it two. The node then waits
  // only for the command answering the sample it published, up to half a period after the
  // sample came (the rest leaves the setpoint time to reach the board before its next sample).
  const bool paced = plant_.paced_by_hardware();
  std::int64_t last_tick = start;
  while (!stop_flag.load()) {
    if (paced && stats_.ticks > 0) {
      const std::int64_t sample_ns = plant_.sample_time_ns();
      wait_for_command((sample_ns != 0 ? sample_ns : steady_now_ns()) + period_ns / 2, stop_flag);
    }
    const std::int64_t now = steady_now_ns();
    if (now >= end) break;
    if (paced) {
      if (stats_.ticks > 0 && now - last_tick > period_ns + period_ns / 2) ++stats_.overruns;
      last_tick = now;
    } else if (now - next > period_ns) {
      ++stats_.overruns;
      next = now;  // do not try to catch up: one step per period of wall time
    }
    if (tick(now)) print_state_line(out, "rig", status_);
    if (out && !warned_incompatible && stats_.incompatible_publishers > 0) {
      warned_incompatible = true;
      std::fprintf(out,
                   "rig: warning: rig %s: a pressure-command publisher was refused for "
                   "incompatible QoS: is the control node at another --rate-hz than this "
                   "node's %g Hz? Give both nodes the same --rate-hz\n",
                   transport_.options().rig.c_str(), transport_.options().rate_hz);
      std::fflush(out);
    }
    if (!paced) {
      next += period_ns;
      sleep_until_ns(next, stop_flag);
    }
  }
  stop(steady_now_ns());
  print_state_line(out, "rig", status_);
  if (out) print_rig_summary(out, stats(), transport_.options().rig);
}

// ---------------------------------------------------------------------------------------------
// Control node log: the real-time path copies each tick's TickRecord into a ring sized up front;
// a writer thread formats them with the tick-log writer (the rig-log formatter `pamctl track`'s
// log is written with), appends them to the file and flushes it every 0.2 s, so at most 0.2 s
// of rows is missing after a crash and none after stop().

namespace {

// The columns of the control node's log: `pamctl track`'s, with the sample's seq after time_s,
// whether the tick commanded after status, and the run last (time restarts with each run).
const std::vector<TickColumn>& control_node_log_columns() {
  static const std::vector<TickColumn> columns = {
      TickColumn::kTime,           TickColumn::kSeq,       TickColumn::kReference,
      TickColumn::kLength,         TickColumn::kLengthEst, TickColumn::kCommand,
      TickColumn::kPressure,       TickColumn::kFiber,     TickColumn::kLoad,
      TickColumn::kSolveMs,        TickColumn::kStatus,    TickColumn::kCommanded,
      TickColumn::kEstimateStatus, TickColumn::kRun};
  return columns;
}

}  // namespace

class ControlNode::Log {
 public:
  // A file log grows in partial_path(path) and is renamed over `path` when the node stops, so
  // an earlier log at `path` survives a node that is killed or fails; `-`, a device or a FIFO
  // is written in place as the rows come (file_io.hpp).
  Log(const std::string& path, const std::vector<std::pair<std::string, std::string>>& metadata)
      : path_(path), writer_(control_node_log_columns()), rows_(1 << 16) {
    const OutputTarget target = resolve_output(path);  // IoError names the path and the reason
    if (target.kind == OutputKind::kStream) {
      file_ = path == "-" ? stdout : std::fopen(target.resolved.c_str(), "w");
    } else {
      partial_ = partial_path(path);
      file_ = std::fopen(partial_.c_str(), "w");
    }
    if (!file_)
      throw IoError("cannot open the control log '" + (partial_.empty() ? path : partial_) +
                    "': " + std::strerror(errno));
    std::vector<std::pair<std::string, std::string>> header = {{"source", "pamctl node control"}};
    header.insert(header.end(), metadata.begin(), metadata.end());
    std::string text;
    writer_.append_header(text, header);
    std::fwrite(text.data(), 1, text.size(), file_);
    std::fflush(file_);
    thread_ = std::thread([this] { write_loop(); });
  }
  ~Log() { close(); }

  bool push(const TickRecord& r) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    if (count_ == rows_.size()) return false;
    rows_[(head_ + count_) % rows_.size()] = r;
    ++count_;
    return true;
  }

  void close() noexcept {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!file_) return;
      closing_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (file_ == stdout)
      std::fflush(file_);
    else
      std::fclose(file_);
    file_ = nullptr;
    if (partial_.empty()) return;
    try {
      finish_growing_output(partial_, path_);
    } catch (const std::exception& e) {  // not the real-time path: the node is stopping
      std::fprintf(stderr, "control: warning: %s\n", e.what());
    }
  }

 private:
  void write_loop() {
    std::vector<TickRecord> batch;
    batch.reserve(rows_.size());
    std::string text;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait_for(lock, std::chrono::milliseconds(200), [&] { return closing_; });
      batch.clear();
      while (count_ > 0) {
        batch.push_back(rows_[head_]);
        head_ = (head_ + 1) % rows_.size();
        --count_;
      }
      const bool last = closing_;
      lock.unlock();
      text.clear();
      for (const TickRecord& r : batch) writer_.append_row(text, r);
      std::fwrite(text.data(), 1, text.size(), file_);
      std::fflush(file_);
      lock.lock();
      if (last && count_ == 0) return;
    }
  }

  std::string path_;
  std::string partial_;  // empty for a stream
  std::FILE* file_ = nullptr;
  const TickLogWriter writer_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<TickRecord> rows_;
  std::size_t head_ = 0, count_ = 0;
  bool closing_ = false;
  std::thread thread_;
};

// ---------------------------------------------------------------------------------------------
// Control node

void ControlNodeSettings::validate() const {
  validate_fields(*this);
  for (const auto& [k, v] : log_metadata)
    if (k.empty() || k.find_first_of("= \t\r\n") != std::string::npos ||
        v.find_first_of("\r\n") != std::string::npos)
      throw ConfigError("ControlNodeSettings.log_metadata",
                        "key '" + k +
                            "': expected one word without '=' and a value without line "
                            "breaks");
}

ControlNode::ControlNode(Transport& transport, Estimator& estimator, Controller& controller,
                         ControlNodeSettings settings, const ReferenceSource* reference)
    : transport_(transport),
      settings_((settings.validate(), std::move(settings))),
      step_(estimator, controller, settings_.safety, settings_.preview_ticks,
            transport.options().period_s()),
      reference_src_(reference),
      preroll_ticks_(std::llround(settings_.preroll_s * transport.options().rate_hz)),
      deadline_ns_(to_ns(transport.options().deadline_s())),
      reference_mm_(settings_.initial_reference_mm) {
  sensor_sub_ = transport.subscription<SensorSample>();
  reference_sub_ = transport.subscription<LengthReference>();
  command_pub_ = transport.publisher<PressureCommand>();
  estimate_pub_ = transport.publisher<LengthEstimate>();
  status_pub_ = transport.publisher<NodeStatus>();
  if (!settings_.log_path.empty())
    log_ = std::make_unique<Log>(settings_.log_path, settings_.log_metadata);
  step_.reset(0.0);
  set_state(NodeState::kControlWaiting, now_stamp_ns(),
            "control %s: up (estimator %.*s, controller %.*s, reference %s), waiting for sensor "
            "samples",
            transport.options().rig.c_str(), static_cast<int>(estimator.kind().size()),
            estimator.kind().data(), static_cast<int>(controller.kind().size()),
            controller.kind().data(),
            reference                      ? std::string(reference->kind()).c_str()
            : std::isfinite(reference_mm_) ? "constant"
                                           : "topic");
}

ControlNode::~ControlNode() = default;

void ControlNode::set_state(NodeState s, std::int64_t stamp_ns, const char* fmt, ...) noexcept {
  va_list args;
  va_start(args, fmt);
  publish_state(status_, *status_pub_, s, stamp_ns, fmt, args);
  va_end(args);
}

ControlStats ControlNode::stats() const noexcept {
  ControlStats s = stats_;
  const StreamHealth h = sensor_sub_->health();
  s.lost += h.lost;
  s.deadline_missed = h.deadline_missed;
  s.incompatible_publishers = h.incompatible;
  // The rig stamps each sample when it takes it, one period apart at its own rate.
  if (have_sample_ && last_seq_ > first_seq_ && last_stamp_ns_ > first_stamp_ns_)
    s.sensor_period_s = static_cast<double>(last_stamp_ns_ - first_stamp_ns_) * 1e-9 /
                        static_cast<double>(last_seq_ - first_seq_);
  return s;
}

bool ControlNode::rate_mismatch() const noexcept {
  if (!have_sample_ || last_seq_ < first_seq_ + 10) return false;
  const double ratio = stats().sensor_period_s / transport_.options().period_s();
  return std::isfinite(ratio) && (ratio < 0.8 || ratio > 1.25);
}

double ControlNode::follow_sequence(const SensorSample& m, std::int64_t now_ns,
                                    NodeState before) noexcept {
  const bool returning =
      before == NodeState::kControlSensorLost || before == NodeState::kControlRigLost;
  const bool restarted = have_sample_ && m.seq <= last_seq_;  // a new rig run counts from 0
  if (!have_sample_ || returning || restarted) {
    // A new run: history from before a gap or from another run must not enter the estimate.
    if (returning && !restarted) stats_.lost += m.seq - last_seq_ - 1;
    if (have_sample_) ++run_;  // time restarts: a new run in the log
    step_.reset(0.0);          // the rig vented: from 0 kPa, rate-limited up
    applied_kpa_ = 0.0;
    first_seq_ = m.seq;
    last_seq_ = m.seq;
    first_stamp_ns_ = m.stamp_ns;
  } else if (m.seq > last_seq_ + 1) {
    stats_.lost += m.seq - last_seq_ - 1;
  }
  const double period_s = transport_.options().period_s();
  const double dt_s =
      m.seq > last_seq_ ? static_cast<double>(m.seq - last_seq_) * period_s : period_s;
  have_sample_ = true;
  last_seq_ = m.seq;
  last_sample_ns_ = now_ns;
  last_stamp_ns_ = m.stamp_ns;
  return dt_s;
}

void ControlNode::update_reference(double time_s, double period_s) noexcept {
  LengthReference ref;
  while (reference_sub_->take(ref))
    if (std::isfinite(ref.length_mm)) reference_mm_ = ref.length_mm;
  if (reference_src_) {
    reference_mm_ = reference_src_->at(std::max(time_s, 0.0));
    if (time_s >= 0.0)
      step_.set_preview(*reference_src_, time_s, period_s, step_.preview_size(), reference_mm_);
    else
      step_.hold_preview(reference_mm_);
  } else {
    step_.hold_preview(reference_mm_);
  }
}

void ControlNode::publish_command(const TickRecord& rec, NodeState before) noexcept {
  PressureCommand pc;
  pc.stamp_ns = now_stamp_ns();
  pc.seq = rec.seq;
  pc.pressure_kpa = rec.command_kpa;
  if (command_pub_->publish(pc) == Status::kOk)
    ++stats_.commands;
  else
    ++stats_.publish_failures;
  if (before == NodeState::kControlRunning) return;
  const char* rig = transport_.options().rig.c_str();
  if (before == NodeState::kControlWaiting)
    set_state(NodeState::kControlRunning, now_stamp_ns(),
              "control %s: sensor samples arriving: commanding", rig);
  else
    set_state(NodeState::kControlRunning, now_stamp_ns(),
              "control %s: sensor samples resumed at seq %llu: commanding again "
              "(estimator and controller reset)",
              rig, static_cast<unsigned long long>(rec.seq));
}

bool ControlNode::on_sample(const SensorSample& m, std::int64_t now_ns) noexcept {
  const NodeState before = status_.state;
  ++stats_.samples;
  const double dt_s = follow_sequence(m, now_ns, before);
  const double period_s = transport_.options().period_s();

  // Plant time: the rig steps exactly one period per sample. Counted in ticks from the run's
  // first sample, less the pre-roll's, as ClosedLoop counts them: the same time axis to the bit.
  StepInput in;
  in.seq = m.seq;
  in.time_s = tick_time_s(static_cast<std::int64_t>(m.seq - first_seq_) - preroll_ticks_, period_s);
  in.dt_s = dt_s;
  in.sample = to_sample(m, in.time_s);
  update_reference(in.time_s, period_s);
  in.reference_mm = reference_mm_;
  in.applied_kpa = applied_kpa_;

  TickRecord rec;
  if (std::isfinite(reference_mm_)) {
    (void)step_.update(in, rec);
    publish_command(rec, before);
    applied_kpa_ = rec.command_kpa;  // the rig applies it until its next sample
  } else {
    (void)step_.observe(in, rec);  // no reference yet: estimate only, no command
  }
  LengthEstimate le;
  le.stamp_ns = m.stamp_ns;
  le.seq = m.seq;
  le.length_mm = rec.length_est_mm;
  le.status = rec.estimate_status;
  // The estimate goes out after the command: the command closes the loop, the estimate is for
  // observers, and a second DDS write before the command would add its cost to the latency.
  if (estimate_pub_->publish(le) != Status::kOk) ++stats_.publish_failures;
  rec.run = run_;
  if (log_ && !log_->push(rec)) ++stats_.log_rows_dropped;
  return status_.state != before;
}

bool ControlNode::check_peer(std::int64_t now_ns) noexcept {
  const StreamHealth h = sensor_sub_->health();
  if (h.alive_writers > 0) had_writer_ = true;
  if (status_.state != NodeState::kControlRunning) return false;
  const char* rig = transport_.options().rig.c_str();
  const double silent_s = static_cast<double>(now_ns - last_sample_ns_) * 1e-9;
  if (had_writer_ && h.alive_writers == 0) {
    ++stats_.loss_events;
    set_state(NodeState::kControlRigLost, now_stamp_ns(),
              "control %s: the rig's liveliness is lost (last sample %.3f s ago): not "
              "commanding",
              rig, silent_s);
    return true;
  }
  if (now_ns - last_sample_ns_ > deadline_ns_) {
    ++stats_.loss_events;
    set_state(NodeState::kControlSensorLost, now_stamp_ns(),
              "control %s: no sensor sample for %.3f s (deadline %.3f s): not commanding", rig,
              silent_s, static_cast<double>(deadline_ns_) * 1e-9);
    return true;
  }
  return false;
}

void ControlNode::stop(std::int64_t) noexcept {
  set_state(NodeState::kControlStopped, now_stamp_ns(),
            "control %s: stopping after %llu samples (%llu lost)", transport_.options().rig.c_str(),
            static_cast<unsigned long long>(stats_.samples),
            static_cast<unsigned long long>(stats().lost));
  if (log_) log_->close();
}

namespace {

// The control node's warnings about its rig, each said once. The two nodes must share one
// rate: say so rather than run on a wrong clock or wait.
struct ControlWarnings {
  bool rate = false, incompatible = false;
  void check(const ControlNode& node, std::FILE* out, const TransportOptions& options) {
    const char* rig = options.rig.c_str();
    if (!rate && node.rate_mismatch()) {
      rate = true;
      const double period_s = node.stats().sensor_period_s;
      std::fprintf(out,
                   "control: warning: rig %s: sensor samples come every %.3g s (%.3g Hz) but "
                   "this node runs at %g Hz: loop time and the controller's dt are wrong; give "
                   "both nodes the same --rate-hz\n",
                   rig, period_s, 1.0 / period_s, options.rate_hz);
      std::fflush(out);
    }
    if (!incompatible && node.stats().incompatible_publishers > 0) {
      incompatible = true;
      std::fprintf(out,
                   "control: warning: rig %s: a sensor publisher was refused for incompatible "
                   "QoS: is the rig node at another --rate-hz than this node's %g Hz? Give both "
                   "nodes the same --rate-hz\n",
                   rig, options.rate_hz);
      std::fflush(out);
    }
  }
};

void print_control_summary(const ControlStats& s, const char* rig, std::FILE* out) {
  std::fprintf(out,
               "control: summary: samples=%llu lost=%llu deadline_missed=%llu "
               "loss_events=%llu commands=%llu publish_failures=%llu log_rows_dropped=%llu "
               "rig=%s\n",
               static_cast<unsigned long long>(s.samples), static_cast<unsigned long long>(s.lost),
               static_cast<unsigned long long>(s.deadline_missed),
               static_cast<unsigned long long>(s.loss_events),
               static_cast<unsigned long long>(s.commands),
               static_cast<unsigned long long>(s.publish_failures),
               static_cast<unsigned long long>(s.log_rows_dropped), rig);
  std::fflush(out);
}

}  // namespace

void ControlNode::run(const std::atomic<bool>& stop_flag, std::FILE* out, double duration_s) {
  print_state_line(out, "control", status_);
  const std::int64_t start = steady_now_ns();
  const std::int64_t end = duration_s > 0.0 ? start + to_ns(duration_s) : INT64_MAX;
  SensorSample m;
  ControlWarnings warnings;
  while (!stop_flag.load()) {
    std::int64_t now = steady_now_ns();
    if (now >= end) break;
    // Wake at the sensor deadline at the latest, so that a loss is reported on time.
    std::int64_t wait_ns = 50'000'000;
    if (status_.state == NodeState::kControlRunning)
      wait_ns =
          std::clamp<std::int64_t>(last_sample_ns_ + deadline_ns_ + 1'000'000 - now, 0, wait_ns);
    sensor_sub_->wait(std::chrono::nanoseconds(wait_ns));
    while (sensor_sub_->take(m)) {
      const std::int64_t arrival = sensor_sub_->health().last_receive_ns;
      if (on_sample(m, arrival != 0 ? arrival : steady_now_ns()))
        print_state_line(out, "control", status_);
    }
    if (check_peer(steady_now_ns())) print_state_line(out, "control", status_);
    if (out) warnings.check(*this, out, transport_.options());
  }
  stop(steady_now_ns());
  print_state_line(out, "control", status_);
  if (out) print_control_summary(stats(), transport_.options().rig.c_str(), out);
}

}  // namespace pamctl::transport
