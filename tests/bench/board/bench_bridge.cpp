// The serial bridge's sensor -> command latency at 1 kHz (issue 19; docs/board-protocol.md,
// "Measured"). Run on demand (bench preset), not in CI:
//
//   bench_bridge [--duration-s 60] [--rate-hz 1000] [--firmware PATH.elf]
//
// Two runs of the same loop, one after the other in the same process:
//   baseline  the rig simulator as the driver (RigSimulator behind a Plant that waits for the
//             next period, as a board does);
//   bridge    BoardPlant on a pty; behind it the reference firmware in simavr, paced to the
//             wall clock (tests/board/board_sim.hpp), its pins wired to the same simulator.
// The loop is the one control tick of ClosedLoop and the control node (ControlStep: a linear
// estimator on pressure and fiber, trained here on the simulator's train set, and the PID
// behind the safety policy), holding 93 mm:
//
//   t_cmd[k] = now; s = plant.step(u, dt); t_sample[k] = when the sample became available to
//   the driver; u = step.update(s)
//
// Latency of tick k = t_cmd[k+1] - t_sample[k], over the ticks whose step got a new sample:
// from the moment the driver has the sample (bridge: the read() from the pty that completed
// the SAMPLE frame, BoardStatus::sample_read_ns; baseline: RigSimulator::step returned) until
// the command is handed back to the driver (the next step() call, whose first act is writing
// the SETPOINT / applying the command). It covers what the PC adds between sensor and
// command: decoding, the conversion to units, the driver's bookkeeping, the estimator, the
// controller; not the line (UART time) nor DDS (bench_transport measures the DDS hop).
// Prints a plain table (`behind`: periods the loop fell behind the wall clock, wall time x
// rate - ticks) and exits non-zero when a frame was lost or dropped on the line or a step got
// no sample.
//
//   bench_bridge --over-dds [--duration-s 60] [--rate-hz 1000] [--domain 126]
//                [--estimator linear|truth] [--tool PATH-TO-pamctl] [--firmware PATH.elf]
//
// The loop a user runs instead (over_dds.hpp): `pamctl node rig --driver sim` then
// `--driver serial:PTY` (this process hosts the firmware in simavr behind the pty), each with
// `pamctl node control --controller pid` over Fast DDS (loopback), the sensor -> command
// latency from the rig node's summary (RigStats: the driver had the sample -> the command
// arrived at the rig node).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/loop/control_step.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

#include "board_sim.hpp"
#include "over_dds.hpp"
#include "wired_rig.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using pamctl::Sample;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

// The simulator as a driver that, like a board, hands out one sample per period: step() takes
// the command, waits for the period's end, then steps the simulator.
class PacedSimulator final : public pamctl::Plant {
 public:
  explicit PacedSimulator(double period_s)
      : sim_(pamctl::SimulatorParams::paper(), 3),
        period_ns_(static_cast<std::int64_t>(1e9 * period_s)) {
    sim_.set_load(1.5);
  }
  void reset(std::uint64_t seed) override { sim_.reset(seed); }
  Sample step(double command_kpa, double dt_s) noexcept override {
    if (next_ns_ == 0) next_ns_ = now_ns();
    next_ns_ += period_ns_;
    const std::int64_t late = now_ns() - next_ns_;
    if (late > period_ns_) {  // a whole period late: missed, start again from now
      ++missed_;
      next_ns_ = now_ns();
    }
    std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(next_ns_)));
    const Sample s = sim_.step(command_kpa, dt_s);
    sample_ns_ = now_ns();
    return s;
  }
  void set_load(double load_n) override { sim_.set_load(load_n); }
  void set_load_profile(const pamctl::LoadProfile& p) override { sim_.set_load_profile(p); }
  double time_s() const noexcept override { return sim_.time_s(); }
  std::int64_t sample_ns() const { return sample_ns_; }
  std::uint64_t missed() const { return missed_; }

 private:
  pamctl::RigSimulator sim_;
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;
  std::int64_t sample_ns_ = 0;
  std::uint64_t missed_ = 0;
};

struct Run {
  std::vector<double> latency_us;
  std::uint64_t ticks = 0;
  double wall_s = 0.0;
};

// The loop: `sample_ns()` says when the driver had the sample of the step just taken.
template <class SampleNs>
Run run_loop(pamctl::Plant& plant, SampleNs sample_ns, pamctl::ControlStep& step, double dt_s,
             double duration_s) {
  Run r;
  const auto n = static_cast<std::size_t>(std::lround(duration_s / dt_s));
  r.latency_us.reserve(n);
  step.reset(0.0);
  step.hold_preview(93.0);
  pamctl::TickRecord rec;
  double command_kpa = 0.0;
  std::int64_t last_sample_ns = 0;
  bool fresh = false;  // the last step returned a new sample
  const std::int64_t start = now_ns();
  for (std::size_t k = 0; k < n; ++k) {
    const std::int64_t cmd_ns = now_ns();
    if (fresh) r.latency_us.push_back(1e-3 * static_cast<double>(cmd_ns - last_sample_ns));
    const Sample s = plant.step(command_kpa, dt_s);
    // A step that got no new sample (BoardStatus::timeouts) has no sensor -> command latency.
    fresh = sample_ns() != last_sample_ns;
    last_sample_ns = sample_ns();
    pamctl::StepInput in;
    in.sample = s;
    in.seq = k;
    in.time_s = pamctl::tick_time_s(static_cast<std::int64_t>(k), dt_s);
    in.dt_s = dt_s;
    in.reference_mm = 93.0;
    (void)step.update(in, rec);
    command_kpa = rec.command_kpa;
    ++r.ticks;
  }
  r.wall_s = 1e-9 * static_cast<double>(now_ns() - start);
  return r;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_bridge: %s\nusage: bench_bridge [--over-dds [--domain D] [--estimator "
               "linear|truth] [--tool PAMCTL]] [--duration-s S] [--rate-hz HZ] "
               "[--firmware PATH.elf]\n",
               why);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  double duration_s = 60.0, rate_hz = 1000.0;
  std::string elf = PAMCTL_FIRMWARE_ELF;
  bool over_dds = false;
  pamctl::bench::OverDdsOptions dds;
  dds.tool = PAMCTL_TOOL_PATH;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--over-dds") {
      over_dds = true;
      continue;
    }
    if (i + 1 >= argc) usage(("missing the value of " + a).c_str());
    if (a == "--domain")
      dds.domain = std::atoi(argv[++i]);
    else if (a == "--estimator")
      dds.estimator = argv[++i];
    else if (a == "--tool")
      dds.tool = argv[++i];
    else if (a == "--duration-s")
      duration_s = std::atof(argv[++i]);
    else if (a == "--rate-hz")
      rate_hz = std::atof(argv[++i]);
    else if (a == "--firmware")
      elf = argv[++i];
    else
      usage(("unknown option " + a).c_str());
  }
  if (!(duration_s > 0.0 && duration_s <= 3600.0)) usage("--duration-s: expected (0, 3600]");
  if (!(rate_hz >= 1.0 && rate_hz <= 1000.0)) usage("--rate-hz: expected 1 ... 1000");
  if (over_dds) {
    if (dds.estimator != "linear" && dds.estimator != "truth")
      usage("--estimator: expected linear or truth");
    dds.duration_s = duration_s;
    dds.rate_hz = rate_hz;
    dds.elf = elf;
    return pamctl::bench::run_over_dds(dds);
  }
  const double dt_s = 1.0 / rate_hz;

  std::printf("training a linear estimator on the simulator's train set ...\n");
  std::fflush(stdout);
  const auto data = pamctl::simulate_set(pamctl::ProtocolSet::kTrain);
  auto estimator =
      pamctl::train_estimator(pamctl::EstimatorKind::kLinear, data, pamctl::TrainSettings{});
  pamctl::PidGains gains;
  gains.feedforward = false;
  pamctl::PidController pid(gains);
  pamctl::ControlStep step(*estimator, pid, pamctl::SafetySettings{}, 20, dt_s);

  std::printf("baseline: the simulator driver, %.0f Hz for %.0f s ...\n", rate_hz, duration_s);
  std::fflush(stdout);
  PacedSimulator sim(dt_s);
  const Run base = run_loop(
      sim, [&] { return sim.sample_ns(); }, step, dt_s, duration_s);

  std::printf("bridge: BoardPlant on a pty, the firmware in simavr, %.0f Hz for %.0f s ...\n",
              rate_hz, duration_s);
  std::fflush(stdout);
  pamctl::test::WiredRig rig;
  pamctl::test::PtyBoard board(elf, [&rig](pamctl::test::BoardSim& b, double dt) { rig(b, dt); });
  pamctl::board::RigConfig config;
  config.rate_hz = rate_hz;
  pamctl::board::BoardPlant plant(board.device(), config);
  const pamctl::board::BoardStatus before = plant.status();
  const double board_start_s = plant.time_s();
  const Run bridge = run_loop(
      plant, [&] { return plant.status().sample_read_ns; }, step, dt_s, duration_s);
  const pamctl::board::BoardStatus& st = plant.status();
  const pamctl::board::LinkStats& link = st.link;
  const std::uint64_t samples = st.samples - before.samples;
  const std::uint64_t lost = link.lost - before.link.lost;
  const std::uint64_t dropped = link.dropped() - before.link.dropped();
  const std::uint64_t timeouts = st.timeouts - before.timeouts;
  const double board_s = plant.time_s() - board_start_s;  // the board's clock over the run

  const double b50 = percentile(base.latency_us, 0.50), b99 = percentile(base.latency_us, 0.99),
               bmax = percentile(base.latency_us, 1.0);
  const double s50 = percentile(bridge.latency_us, 0.50), s99 = percentile(bridge.latency_us, 0.99),
               smax = percentile(bridge.latency_us, 1.0);
  std::printf("\nsensor -> command latency at %.0f Hz, %.0f s per driver\n", rate_hz, duration_s);
  // Periods the loop fell behind by: the wall time in periods minus the ticks it took.
  const auto behind = [rate_hz](const Run& r) {
    return std::max(0.0, std::round(r.wall_s * rate_hz) - static_cast<double>(r.ticks));
  };
  std::printf("%-34s %9s %9s %9s %8s %8s %8s\n", "driver", "p50_us", "p99_us", "max_us", "ticks",
              "wall_s", "behind");
  std::printf("%-34s %9.1f %9.1f %9.1f %8llu %8.1f %8.0f\n", "simulator (baseline)", b50, b99, bmax,
              static_cast<unsigned long long>(base.ticks), base.wall_s, behind(base));
  std::printf("%-34s %9.1f %9.1f %9.1f %8llu %8.1f %8.0f\n", "serial bridge (simavr firmware)", s50,
              s99, smax, static_cast<unsigned long long>(bridge.ticks), bridge.wall_s,
              behind(bridge));
  std::printf("ratio bridge/simulator: p50 %.2f, p99 %.2f (target p99 <= 1.5 and <= 2000 us)\n",
              s50 / b50, s99 / b99);
  std::printf("\nline and deadlines (bridge run)\n");
  std::printf("%-44s %llu\n", "SAMPLE frames received", static_cast<unsigned long long>(samples));
  std::printf("%-44s %llu\n", "frames lost (sequence gaps, LinkStats.lost)",
              static_cast<unsigned long long>(lost));
  std::printf("%-44s %llu\n", "frames dropped (LinkStats.dropped())",
              static_cast<unsigned long long>(dropped));
  std::printf("%-44s %llu\n", "steps without a sample (BoardStatus.timeouts)",
              static_cast<unsigned long long>(timeouts));
  std::printf("%-44s %llu\n", "samples not stepped on (two in one read)",
              static_cast<unsigned long long>(samples > bridge.ticks ? samples - bridge.ticks : 0));
  std::printf("%-44s %.3f s in %.3f s wall (board clock / wall)\n",
              "board clock over the run (sample stamps)", board_s, bridge.wall_s);
  std::printf("%-44s %llu\n", "baseline periods missed (a whole period late)",
              static_cast<unsigned long long>(sim.missed()));
  const bool ok = lost == 0 && dropped == 0 && timeouts == 0;
  std::printf("%s\n", ok ? "no frame lost" : "FRAMES LOST OR DROPPED, OR STEPS WITHOUT A SAMPLE");
  return ok ? 0 : 1;
}
