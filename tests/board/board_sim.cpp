#include "board_sim.hpp"

#include <avr_adc.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <stdexcept>

namespace pamctl::test {
namespace {

constexpr std::uint32_t kClockHz = 16000000;
constexpr std::uint16_t kOcr1aL = 0x88;  // OCR1A in the ATmega328P's data space
constexpr std::uint16_t kOcr1aH = 0x89;

avr_irq_t* uart_irq(avr_t* avr, int which) {
  return avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), which);
}

}  // namespace

BoardSim::BoardSim(const std::string& elf) {
  elf_firmware_t fw;
  std::memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(elf.c_str(), &fw) != 0)
    throw std::runtime_error("simavr cannot read the firmware '" + elf + "'");
  avr_ = avr_make_mcu_by_name("atmega328p");
  if (avr_ == nullptr) throw std::runtime_error("simavr has no atmega328p");
  avr_init(avr_);
  avr_load_firmware(avr_, &fw);
  avr_->frequency = kClockHz;
  avr_->vcc = avr_->avcc = avr_->aref = 5000;
  // No console echo and no sleeping in the UART model: the tests own the line.
  std::uint32_t flags = 0;
  avr_ioctl(avr_, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(avr_, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(uart_irq(avr_, UART_IRQ_OUTPUT), &BoardSim::on_output, this);
  avr_irq_register_notify(uart_irq(avr_, UART_IRQ_OUT_XON), &BoardSim::on_xon, this);
  avr_irq_register_notify(uart_irq(avr_, UART_IRQ_OUT_XOFF), &BoardSim::on_xoff, this);
  for (int c = 0; c < 6; ++c) set_adc_mv(c, 0);
}

BoardSim::~BoardSim() {
  if (avr_ != nullptr) avr_terminate(avr_);
}

void BoardSim::set_adc_mv(int channel, std::uint32_t mv) {
  avr_raise_irq(avr_io_getirq(avr_, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + channel), mv);
}

void BoardSim::send(const std::uint8_t* bytes, std::size_t n) {
  input_.insert(input_.end(), bytes, bytes + n);
}

void BoardSim::feed_input() {
  while (xon_ && !input_.empty()) {
    const std::uint8_t b = input_.front();
    input_.pop_front();
    avr_raise_irq(uart_irq(avr_, UART_IRQ_INPUT), b);
  }
}

void BoardSim::run_for(double seconds) {
  const auto end = avr_->cycle + static_cast<avr_cycle_count_t>(seconds * kClockHz);
  while (avr_->cycle < end) {
    feed_input();
    const int state = avr_run(avr_);
    if (state == cpu_Done || state == cpu_Crashed)
      throw std::runtime_error("the firmware stopped in the simulator (state " +
                               std::to_string(state) + ")");
  }
}

std::vector<std::uint8_t> BoardSim::take_output() {
  std::vector<std::uint8_t> out;
  out.swap(output_);
  return out;
}

std::uint16_t BoardSim::pwm_counts() const {
  return static_cast<std::uint16_t>(avr_->data[kOcr1aL] | (avr_->data[kOcr1aH] << 8));
}

void BoardSim::reset() {
  avr_reset(avr_);
  input_.clear();
}

double BoardSim::time_s() const { return static_cast<double>(avr_->cycle) / kClockHz; }

void BoardSim::on_output(avr_irq_t*, std::uint32_t value, void* self) {
  static_cast<BoardSim*>(self)->output_.push_back(static_cast<std::uint8_t>(value));
}

void BoardSim::on_xon(avr_irq_t*, std::uint32_t, void* self) {
  static_cast<BoardSim*>(self)->xon_ = true;
}

void BoardSim::on_xoff(avr_irq_t*, std::uint32_t, void* self) {
  static_cast<BoardSim*>(self)->xon_ = false;
}

PtyBoard::PtyBoard(const std::string& elf, Physics physics)
    : sim_(elf), physics_(std::move(physics)) {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
    throw std::runtime_error("cannot make a pseudo-terminal");
  device_ = ::ptsname(master_);
  termios t{};
  ::tcgetattr(master_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(master_, TCSANOW, &t);
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  thread_ = std::thread([this] { loop(); });
}

PtyBoard::~PtyBoard() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (master_ >= 0) ::close(master_);
}

void PtyBoard::with_board(const std::function<void(BoardSim&)>& f) {
  std::lock_guard<std::mutex> lock(mutex_);
  f(sim_);
}

void PtyBoard::loop() {
  using Clock = std::chrono::steady_clock;
  constexpr double kStepS = 0.001;
  const auto start = Clock::now();
  double simulated = 0.0;
  std::uint8_t buf[512];
  while (!stop_) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // PC -> board
      for (;;) {
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n <= 0) break;
        if (!unplugged_) sim_.send(buf, static_cast<std::size_t>(n));
      }
      physics_(sim_, kStepS);
      sim_.run_for(kStepS);
      // board -> PC (a full pty buffer drops bytes, as a real line would)
      auto out = sim_.take_output();
      if (const int every = corrupt_every_; every > 0)
        for (auto& b : out)
          if (++sent_ % static_cast<std::uint64_t>(every) == 0) b ^= 0x10;
      if (!unplugged_ && !out.empty()) (void)!::write(master_, out.data(), out.size());
    }
    simulated += kStepS;
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(simulated)));
  }
}

}  // namespace pamctl::test
