#pragma once
/// @file
/// The rig node and the control node (docs/transport.md): the two ends of a rig's topics, on
/// any Transport. `pamctl node rig|control` runs them over Fast DDS; tests also run them on
/// the in-process transport.
///
/// Each node has a real-time part (RigNode::tick, ControlNode::on_sample / check_peer: never
/// throw, allocate or print) and a host loop (run) that paces it, prints one line per state
/// change and stops when asked.

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/controllers/controller.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/loop/control_step.hpp>
#include <pamctl/plant.hpp>
#include <pamctl/transport/latency_histogram.hpp>
#include <pamctl/transport/transport.hpp>

namespace pamctl::transport {

/// Counters of a rig node.
struct RigStats {
  std::uint64_t ticks = 0;             ///< plant steps taken
  std::uint64_t commands = 0;          ///< pressure commands received
  std::uint64_t vent_events = 0;       ///< times the rig vented for lack of commands
  std::uint64_t publish_failures = 0;  ///< samples the transport refused
  std::uint64_t overruns = 0;          ///< ticks started more than one period late
  std::uint64_t fault_events = 0;      ///< times the plant's hardware failed (PlantHealth)
  /// Command publishers the transport refused for incompatible QoS: on DDS a control node at
  /// another --rate-hz offers another deadline (DDS count). run() prints a warning once.
  std::uint32_t incompatible_publishers = 0;
  /// Sensor -> command latency: for each command whose seq is that of a sample this node
  /// published in the last RigNode::kLatencyWindow ticks, from the moment the driver had the
  /// sample (Plant::sample_time_ns(), e.g. when the board's SAMPLE frame was read; for the
  /// simulator the moment its step returned) to the command's arrival at this node (the
  /// transport's receive time). Commands with another seq, or whose arrival time is not known
  /// exactly (another command arrived while it was taken), are not counted.
  std::uint64_t latency_count = 0;
  double latency_p50_us = kNotMeasured;  ///< median [us] (NaN before the first)
  double latency_p99_us = kNotMeasured;  ///< 99th percentile [us]
  double latency_max_us = kNotMeasured;  ///< longest [us]
};

/// The simulated (or real) E/P regulator and sensor board on the rig's topics. Every period
/// it applies the latest PressureCommand to the plant and publishes the SensorSample. When no
/// command arrived for the stream deadline (TransportOptions::deadline_s) or the controller's
/// liveliness is lost, it vents (commands 0 kPa) and publishes a NodeStatus saying why; it
/// resumes with the next command. It measures its sensor -> command latency (RigStats).
class RigNode {
 public:
  /// Ticks a command may come after its sample and still be counted in the latency.
  static constexpr std::size_t kLatencyWindow = 64;

  /// `transport` and `plant` must outlive the node. Creates the publishers and subscriptions.
  RigNode(Transport& transport, Plant& plant);
  ~RigNode();

  /// One period at steady-clock time `now_ns`: takes the newest command, decides the state,
  /// steps the plant by one period, publishes the sample (and a status on a state change).
  /// Returns true when the state changed. Real-time safe.
  bool tick(std::int64_t now_ns) noexcept;
  /// Publishes the final status (kRigStopped) and vents; call once before destruction.
  void stop(std::int64_t now_ns) noexcept;
  /// Paces tick() at the rate until `stop_flag` is set or `duration_s` (> 0) passes, printing
  /// each state change as one line on `out`, then stop(); prints a summary line at the end.
  /// On a plant paced by its hardware (Plant::paced_by_hardware(): a sensor board, whose step
  /// returns its next sample) the hardware sets the rate: run() does not sleep, it waits for the
  /// command answering the last sample, at most half a period after that sample came
  /// (Plant::sample_time_ns()), then ticks; an overrun is a tick more than 1.5 periods after the
  /// one before.
  void run(const std::atomic<bool>& stop_flag, std::FILE* out, double duration_s = 0.0);

  NodeState state() const noexcept { return status_.state; }
  /// The last status published.
  const NodeStatus& status() const noexcept { return status_; }
  /// Counters and the latency's quantiles (computed here from the histogram). Real-time safe.
  RigStats stats() const noexcept;
  /// The command applied at the last tick [kPa] (0 while vented).
  double applied_command_kpa() const noexcept { return applied_kpa_; }

 private:
  void set_state(NodeState s, std::int64_t stamp_ns, const char* fmt, ...) noexcept
      __attribute__((format(printf, 4, 5)));
  // The latency's two ends: when the driver had the sample `seq` (after the plant's step;
  // `entry_ns` is the steady time at tick() entry, so that the simulator's sample time is on
  // the tick's clock), and the arrival of a command for it.
  void note_sample_time(std::uint64_t seq, std::int64_t now_ns, std::int64_t entry_ns) noexcept;
  void note_command(std::uint64_t seq, std::int64_t arrival_ns) noexcept;
  // Takes the latest command, if one came (`h`: the subscription's health before taking it).
  void take_command(const StreamHealth& h, std::int64_t now_ns) noexcept;
  // The node's state after a tick's command and the plant's health; says so when it changes.
  void update_state(const StreamHealth& h, std::int64_t now_ns) noexcept;
  // Blocks until a command is queued, steady time `until_ns` or `stop`.
  void wait_for_command(std::int64_t until_ns, const std::atomic<bool>& stop) noexcept;

  struct SampleTime {
    std::uint64_t seq = 0;
    std::int64_t ns = 0;
    bool valid = false;  // a new sample not yet answered by a command
  };

  Transport& transport_;
  Plant& plant_;
  double period_s_;
  std::int64_t deadline_ns_;
  std::unique_ptr<Publisher<SensorSample>> sensor_pub_;
  std::unique_ptr<Publisher<NodeStatus>> status_pub_;
  std::unique_ptr<Subscription<PressureCommand>> command_sub_;
  NodeStatus status_;
  RigStats stats_;
  std::uint64_t seq_ = 0;
  double command_kpa_ = 0.0;
  double applied_kpa_ = 0.0;
  std::int64_t last_command_ns_ = 0;  // steady clock; 0 = none yet
  bool had_writer_ = false;
  std::array<SampleTime, kLatencyWindow> sample_times_{};  // by seq % kLatencyWindow
  std::int64_t last_driver_ns_ = 0;                        // the plant's last sample_time_ns()
  LatencyHistogram latency_;
};

/// Counters of a control node.
struct ControlStats {
  std::uint64_t samples = 0;           ///< sensor samples received
  std::uint64_t lost = 0;              ///< sensor samples lost (gaps in seq, transport drops)
  std::uint64_t deadline_missed = 0;   ///< deadline periods without a sample (DDS count)
  std::uint64_t loss_events = 0;       ///< times the node stopped commanding
  std::uint64_t commands = 0;          ///< pressure commands published
  std::uint64_t publish_failures = 0;  ///< messages the transport refused
  std::uint64_t log_rows_dropped = 0;  ///< log rows lost because the writer fell behind
  /// The rig's sample period measured from the samples' stamps and seq since the run (or the
  /// last resume) began [s]; NaN before two samples. ControlNode::rate_mismatch() compares it
  /// with the node's own period.
  double sensor_period_s = kNotMeasured;
  /// Sensor publishers the transport refused for incompatible QoS: on DDS a rig node at
  /// another --rate-hz offers another deadline (DDS count).
  std::uint32_t incompatible_publishers = 0;
};

/// Settings of the control node.
struct ControlNodeSettings {
  /// The safety policy every command passes through (the same as ClosedLoop's): hold, vent,
  /// clamp to [min_kpa, max_kpa], rate limit.
  SafetySettings safety;
  /// Reference before any LengthReference arrives [mm]; NaN: do not command until one does.
  /// Ignored when a ReferenceSource is given.
  double initial_reference_mm = kNotMeasured;
  /// With a ReferenceSource: time after the first sample during which the reference is held
  /// at its value at 0 (ClosedLoop's closed-loop pre-roll); loop time is negative then [s].
  /// Counted in whole periods (rounded to the nearest), as ClosedLoop counts its pre-roll.
  double preroll_s = 0.0;
  /// Reference preview handed to the controller, <= 10000; at least
  /// Controller::preview_ticks() at the period whatever is set here.
  std::size_t preview_ticks = 20;
  /// Rig log of every sample (empty: none), one TickRecord per row written by the tick-log
  /// writer of `pamctl track`'s log (pamctl/loop/tick_log.hpp): its columns with `seq` after
  /// `time_s` and `commanded` after `status`. A file grows in partial_path(log_path) (flushed
  /// every 0.2 s) and is renamed over `log_path` when the node stops, so an earlier log there
  /// is replaced only by a complete one; `-`, a device or a FIFO is written as the rows come.
  std::string log_path;
  /// Metadata written at the top of the log as `# key=value` lines after `# source=...` (the
  /// tool puts its provenance there: docs/rig-log.md). Keys one word without '=', values
  /// without line breaks; checked by validate().
  std::vector<std::pair<std::string, std::string>> log_metadata;
  /// The fields, their ranges and help (validate()). log_path and log_metadata are listed
  /// for their names; validate() checks the metadata's keys and values itself.
  [[nodiscard]] static auto fields() {
    using S = ControlNodeSettings;
    return field_list<S>(
        "ControlNodeSettings", RangeNotation::kInterval,
        field("safety", &S::safety, "", "hold / vent / clamp / rate limit"),
        field("initial_reference_mm", &S::initial_reference_mm, "mm",
              "reference before any LengthReference arrives (NaN: wait for one)")
            .check(
                [](const S& s) {
                  const double r = s.initial_reference_mm;
                  return std::isnan(r) || (std::isfinite(r) && r > 0.0);
                },
                "a length > 0 mm or NaN (wait for the reference topic)"),
        field("preroll_s", &S::preroll_s, "s", "reference held at its start value this long")
            .min(0.0)
            .max(600.0),
        field("preview_ticks", &S::preview_ticks, "", "reference preview handed to the controller")
            .min(0.0)
            .max(10000.0),
        field("log_path", &S::log_path, "", "CSV log of every sample (empty: none)"),
        field("log_metadata", &S::log_metadata, "", "`# key=value` lines at the top of the log"));
  }
  /// Throws ConfigError naming the field and its allowed range.
  void validate() const;
};

/// The controller on the rig's topics: for each SensorSample it runs the ControlStep that
/// ClosedLoop runs (estimator, then the controller behind the safety policy) and publishes a
/// PressureCommand (seq = the sample's seq) and a LengthEstimate. Loop time and
/// the controller's dt_s come from the samples' seq and the rate (the rig steps its plant by
/// exactly one period per sample), not from wall-clock stamps.
/// When the sensor deadline passes or the rig's liveliness is lost it stops commanding (the
/// rig then vents) and publishes a NodeStatus; it resumes, with estimator and controller
/// reset, when samples return.
class ControlNode {
 public:
  /// `transport`, `estimator`, `controller` and `reference` (optional: without it the node
  /// follows the reference topic) must outlive the node. Throws ConfigError for bad settings,
  /// IoError when the log cannot be opened.
  ControlNode(Transport& transport, Estimator& estimator, Controller& controller,
              ControlNodeSettings settings, const ReferenceSource* reference = nullptr);
  ~ControlNode();

  /// Handles one sample that arrived at steady time `now_ns`. Real-time safe. True when the
  /// state changed.
  bool on_sample(const SensorSample& sample, std::int64_t now_ns) noexcept;
  /// Checks the sensor deadline and the rig's liveliness at `now_ns`. True when the state
  /// changed. Real-time safe.
  bool check_peer(std::int64_t now_ns) noexcept;
  /// Publishes the final status (kControlStopped) and completes the log.
  void stop(std::int64_t now_ns) noexcept;
  /// Handles samples as they arrive until `stop_flag` is set or `duration_s` (> 0) passes,
  /// printing each state change as one line on `out`; then stop() and a summary line.
  void run(const std::atomic<bool>& stop_flag, std::FILE* out, double duration_s = 0.0);

  NodeState state() const noexcept { return status_.state; }
  const NodeStatus& status() const noexcept { return status_; }
  /// Counters (lost and deadline_missed include the transport's counts).
  ControlStats stats() const noexcept;
  /// True when at least 10 samples of the current run came at a period (stats().sensor_period_s)
  /// more than 25 % away from this node's (the rig node runs at another rate: loop time and
  /// the controller's dt_s would be wrong). run() prints a warning once. Real-time safe.
  bool rate_mismatch() const noexcept;

 private:
  class Log;
  void set_state(NodeState s, std::int64_t stamp_ns, const char* fmt, ...) noexcept
      __attribute__((format(printf, 4, 5)));
  // on_sample()'s steps: the sample's place in its run (a new run resets the step; returns the
  // plant time step), the reference of the tick (and the controller's preview), and the
  // command's publication with the state it puts the node in.
  double follow_sequence(const SensorSample& m, std::int64_t now_ns, NodeState before) noexcept;
  void update_reference(double time_s, double period_s) noexcept;
  void publish_command(const TickRecord& rec, NodeState before) noexcept;

  Transport& transport_;
  ControlNodeSettings settings_;
  ControlStep step_;  // estimator -> safety -> controller -> command shaping, as ClosedLoop's
  const ReferenceSource* reference_src_;
  std::int64_t preroll_ticks_;  // the pre-roll in whole periods
  std::int64_t deadline_ns_;
  std::unique_ptr<Subscription<SensorSample>> sensor_sub_;
  std::unique_ptr<Subscription<LengthReference>> reference_sub_;
  std::unique_ptr<Publisher<PressureCommand>> command_pub_;
  std::unique_ptr<Publisher<LengthEstimate>> estimate_pub_;
  std::unique_ptr<Publisher<NodeStatus>> status_pub_;
  std::unique_ptr<Log> log_;
  NodeStatus status_;
  ControlStats stats_;
  double reference_mm_;
  bool have_sample_ = false;
  bool had_writer_ = false;
  std::uint64_t last_seq_ = 0;
  std::uint64_t first_seq_ = 0;
  std::uint64_t run_ = 0;  // runs started since the first sample (TickRecord::run)
  // The command the rig runs under until the next sample (TickRecord::applied_kpa of the next
  // tick): the last one sent in this run; 0 at a run's start (the rig vents before a run).
  double applied_kpa_ = 0.0;
  std::int64_t last_sample_ns_ = 0;  // steady clock
  std::int64_t first_stamp_ns_ = 0;  // stamp of the run's first sample (rate_mismatch)
  std::int64_t last_stamp_ns_ = 0;
};

}  // namespace pamctl::transport
