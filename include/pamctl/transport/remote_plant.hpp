#pragma once
/// @file
/// A rig node on the transport seen as a Plant: `pamctl track --rig dds:NAME` closes the same
/// loop as on the simulator, but on a rig that runs elsewhere (`pamctl node rig`, with the
/// simulator or a real board behind it).
#include <cstdint>
#include <memory>

#include <pamctl/fields.hpp>
#include <pamctl/plant.hpp>
#include <pamctl/transport/transport.hpp>

namespace pamctl::transport {

/// How a RemotePlant waits for its rig.
struct RemotePlantSettings {
  /// reset() waits this long for the rig node's first sample [s], (0, 600].
  double connect_timeout_s = 10.0;
  /// step() waits this many rig periods for the next sample before it returns a sample with
  /// nothing measured and reports the rig lost [periods], [1, 100].
  double sample_timeout_periods = 3.0;

  /// The fields, their ranges and help (validate()).
  [[nodiscard]] static auto fields() {
    using S = RemotePlantSettings;
    return field_list<S>("RemotePlantSettings", RangeNotation::kInterval,
                         field("connect_timeout_s", &S::connect_timeout_s, "s",
                               "how long reset() waits for the rig node's first sample")
                             .above(0.0)
                             .max(600.0),
                         field("sample_timeout_periods", &S::sample_timeout_periods, "periods",
                               "how long step() waits for the next sample")
                             .min(1.0)
                             .max(100.0));
  }
  /// Throws ConfigError naming the field and its allowed range.
  void validate() const { validate_fields(*this); }
};

/// Counters of a RemotePlant since its reset().
struct RemotePlantStats {
  std::uint64_t steps = 0;             ///< step() calls
  std::uint64_t samples = 0;           ///< sensor samples taken
  std::uint64_t skipped = 0;           ///< samples that came while the loop was late (seq gaps)
  std::uint64_t timeouts = 0;          ///< steps that got no sample in time
  std::uint64_t publish_failures = 0;  ///< commands the transport refused
};

/// The rig node of `transport.options().rig` as a Plant. step() publishes the command (answering
/// the last sample's seq) and waits for the rig's next sample: the rig node's clock paces the
/// loop, one step per rig period, as `pamctl node control` is paced. The load is the rig's
/// own (a hung weight, or `pamctl node rig --load-n`): samples carry it, and set_load() and
/// set_load_profile() have no effect (`pamctl track` refuses --load-n for a DDS rig).
class RemotePlant final : public Plant {
 public:
  /// `transport` must outlive the plant; its rate_hz must be the rig node's rate.
  explicit RemotePlant(Transport& transport, const RemotePlantSettings& settings = {});
  ~RemotePlant() override;

  /// Drops queued samples and waits for the rig node's next one (up to connect_timeout_s);
  /// throws pamctl::Error when none comes. `seed` is unused: the rig is what it is.
  void reset(std::uint64_t seed) override;
  /// Publishes `command_kpa` and returns the rig's next sample, its `time_s` counted in rig
  /// periods since reset(). Real-time safe; a rig that stays silent gives a sample with nothing
  /// measured (NaN) and health() not ok.
  Sample step(double command_kpa, double dt_s) noexcept override;
  /// No effect: the load is set where the rig runs.
  void set_load(double load_n) override;
  /// No effect: the load is set where the rig runs.
  void set_load_profile(const LoadProfile& profile) override;
  double time_s() const noexcept override { return time_s_; }
  /// Not ok while the rig node is silent or its liveliness is lost.
  PlantHealth health() const noexcept override;

  const RemotePlantStats& stats() const noexcept { return stats_; }

 private:
  [[nodiscard]] bool take_next(Sample& out) noexcept;

  Transport& transport_;
  RemotePlantSettings settings_;
  double period_s_;
  std::unique_ptr<Publisher<PressureCommand>> command_pub_;
  std::unique_ptr<Subscription<SensorSample>> sensor_sub_;
  RemotePlantStats stats_;
  std::uint64_t last_seq_ = 0;
  std::uint64_t first_seq_ = 0;
  bool have_sample_ = false;
  bool lost_ = false;
  std::uint64_t fault_events_ = 0;
  double time_s_ = 0.0;
};

}  // namespace pamctl::transport
