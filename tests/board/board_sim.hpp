#pragma once
/// @file
/// The board firmware in the AVR simulator: simavr runs the same pamctl_board.elf a user
/// flashes on an ATmega328P; its UART is connected to byte queues, its ADC pins are fed in
/// millivolts and its regulator output is read back as the PWM compare value (OCR1A). Time is
/// simulated: run_for() advances the MCU by that many seconds of its 16 MHz clock.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

struct avr_t;
struct avr_irq_t;

namespace pamctl::test {

class BoardSim {
 public:
  /// Loads `elf` into a simulated ATmega328P at 16 MHz with 5 V supplies. Throws
  /// std::runtime_error when the file cannot be loaded.
  explicit BoardSim(const std::string& elf);
  ~BoardSim();
  BoardSim(const BoardSim&) = delete;
  BoardSim& operator=(const BoardSim&) = delete;

  /// Sets the voltage on ADC pin `channel` (0..5) [mV, 0..5000].
  void set_adc_mv(int channel, std::uint32_t mv);
  /// Queues bytes for the board's UART receiver (delivered at the line's rate).
  void send(const std::uint8_t* bytes, std::size_t n);
  void send(const std::vector<std::uint8_t>& bytes) { send(bytes.data(), bytes.size()); }
  /// Runs the MCU for `seconds` of simulated time. Throws if the firmware crashes or stops.
  void run_for(double seconds);
  /// The bytes the board sent since the last call.
  std::vector<std::uint8_t> take_output();
  /// The regulator output: the PWM compare value OCR1A (0 ... 1023).
  std::uint16_t pwm_counts() const;
  /// Simulated time since the start [s].
  double time_s() const;
  /// Presses the reset button: the firmware starts again (and says HELLO).
  void reset();

 private:
  static void on_output(avr_irq_t* irq, std::uint32_t value, void* self);
  static void on_xon(avr_irq_t* irq, std::uint32_t value, void* self);
  static void on_xoff(avr_irq_t* irq, std::uint32_t value, void* self);
  void feed_input();

  avr_t* avr_ = nullptr;
  std::deque<std::uint8_t> input_;
  std::vector<std::uint8_t> output_;
  bool xon_ = true;
};

/// The firmware behind a pseudo-terminal, in real time: a thread runs the simulated board paced
/// to the wall clock and copies bytes between its UART and the pty, so that a program opens
/// device() as it would open /dev/ttyACM0. `physics` is called every simulated millisecond
/// with the board (read the PWM, set the ADC pins): the rig the board is wired to.
class PtyBoard {
 public:
  using Physics = std::function<void(BoardSim& board, double dt_s)>;
  PtyBoard(const std::string& elf, Physics physics);
  ~PtyBoard();
  PtyBoard(const PtyBoard&) = delete;
  PtyBoard& operator=(const PtyBoard&) = delete;

  /// The pty's slave device, e.g. "/dev/pts/3".
  const std::string& device() const { return device_; }
  /// Runs `f` on the board with the simulation held (e.g. to read the PWM).
  void with_board(const std::function<void(BoardSim&)>& f);
  /// Pulls the cable: the board stops hearing and being heard (true) or is back (false).
  void set_unplugged(bool unplugged) { unplugged_ = unplugged; }
  /// A noisy line: one bit of every `every`-th byte the board sends is flipped (0: clean).
  void set_corruption(int every) { corrupt_every_ = every; }

 private:
  void loop();

  BoardSim sim_;
  Physics physics_;
  int master_ = -1;
  std::string device_;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> unplugged_{false};
  std::atomic<int> corrupt_every_{0};
  std::uint64_t sent_ = 0;
  std::thread thread_;
};

}  // namespace pamctl::test
