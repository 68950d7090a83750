#pragma once
/// @file
/// The board firmware in the AVR simulator: simavr runs the same pamctl_board.elf a user
/// flashes on an ATmega328P; its UART is connected to byte queues, its ADC pins are fed in
/// millivolts and its regulator output is read back as the PWM compare value (OCR1A). Time is
/// simulated: run_for() advances the MCU by that many seconds of its 16 MHz clock.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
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

}  // namespace pamctl::test
