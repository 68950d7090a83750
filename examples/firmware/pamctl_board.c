/* Reference firmware of the rig's sensor board: an ATmega328P (Arduino Uno class) at 16 MHz
 * that samples the sensors, drives the E/P regulator and speaks the pamctl wire protocol
 * (docs/board-protocol.md) over its UART. Plain avr-libc C; the frames are built and checked
 * by include/pamctl/board/wire.h, the same code the PC side runs.
 *
 * Wiring (docs/board-protocol.md, "Reference firmware"):
 *   ADC0 (A0)  pressure sensor output      ADC1 (A1)  photo-IC on the fiber
 *   ADC2 (A2)  load cell amplifier         ADC3 (A3)  laser displacement meter (optional)
 *   OC1A (D9)  PWM, 10 bit at 15.6 kHz, through an RC low-pass into the regulator's 0-5 V input
 *   UART       500 000 baud, 8N1
 *
 * Behaviour: a HELLO after reset; SAMPLEs at the configured rate (1 ms timer, the rate is a
 * divisor of 1000 Hz); the last valid SETPOINT drives the PWM; no valid SETPOINT for the
 * watchdog time vents (PWM 0) and sets the VENTED flag: the last line of safety is here. A
 * CONFIG sets rate and watchdog, restarts the check of the PC's sequence numbers and is
 * answered by a HELLO; a setpoint far out of sequence is acted on only when the next one
 * continues it (wire.h, pamctl_wire_seq_check). Bad frames are dropped and flagged (RX_ERRORS in
 * the next sample). It speaks wire protocol version 2 (CRC-32C) and accepts only version 2
 * frames; each SAMPLE carries the sequence number of the last SETPOINT applied before it was
 * taken (applied_seq, flag APPLIED), so the PC knows which sample first shows a command. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <stdint.h>

#include <pamctl/board/wire.h>

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#define FW_MAJOR (PAMCTL_BOARD_WIRE_VERSION == 1 ? 1 : 2) /* 1.0.0 spoke version 1 */
#define FW_MINOR 0
#define FW_PATCH 0
#define UART_BAUD 500000UL
#ifndef PAMCTL_BOARD_CHANNELS
#define PAMCTL_BOARD_CHANNELS 3 /* 4 with the laser on ADC3 */
#endif
#define DEFAULT_PERIOD_MS 10   /* 100 Hz */
#define DEFAULT_WATCHDOG_MS 250
#define SETPOINT_MAX 1023u
/* The wire protocol version spoken and accepted: 2; 1 builds the old board's firmware (CRC-16,
 * no applied_seq), which the tests use to check that the PC still drives it. */
#ifndef PAMCTL_BOARD_WIRE_VERSION
#define PAMCTL_BOARD_WIRE_VERSION PAMCTL_WIRE_VERSION
#endif
#define WIRE_FIXED \
  (PAMCTL_BOARD_WIRE_VERSION == 1 ? PAMCTL_WIRE_SAMPLE_FIXED_V1 : PAMCTL_WIRE_SAMPLE_FIXED_V2)

static const uint8_t kChannelIds[4] = {PAMCTL_WIRE_CH_PRESSURE, PAMCTL_WIRE_CH_FIBER,
                                       PAMCTL_WIRE_CH_LOAD, PAMCTL_WIRE_CH_LASER};

/* ---- time: a 1 ms tick from timer 0 ---------------------------------------------------- */
static volatile uint32_t g_ms;

ISR(TIMER0_COMPA_vect) { ++g_ms; }

static uint32_t now_ms(void) {
  uint32_t t;
  uint8_t sreg = SREG;
  cli();
  t = g_ms;
  SREG = sreg;
  return t;
}

/* ---- UART with interrupt-driven ring buffers ------------------------------------------- */
#define RX_SIZE 128u
#define TX_SIZE 256u
static volatile uint8_t g_rx[RX_SIZE];
static volatile uint8_t g_rx_head, g_rx_tail, g_rx_overflow;
static volatile uint8_t g_tx[TX_SIZE];
static volatile uint8_t g_tx_head, g_tx_tail;

ISR(USART_RX_vect) {
  const uint8_t b = UDR0;
  const uint8_t next = (uint8_t)((g_rx_head + 1u) % RX_SIZE);
  if (next == g_rx_tail) {
    g_rx_overflow = 1;
    return;
  }
  g_rx[g_rx_head] = b;
  g_rx_head = next;
}

ISR(USART_UDRE_vect) {
  if (g_tx_head == g_tx_tail) {
    UCSR0B &= (uint8_t)~(1u << UDRIE0);
    return;
  }
  UDR0 = g_tx[g_tx_tail];
  g_tx_tail = (uint8_t)((g_tx_tail + 1u) % TX_SIZE);
}

static void uart_init(void) {
  UCSR0A = (uint8_t)(1u << U2X0);
  const uint16_t ubrr = (uint16_t)(F_CPU / 8u / UART_BAUD - 1u);
  UBRR0H = (uint8_t)(ubrr >> 8);
  UBRR0L = (uint8_t)ubrr;
  UCSR0C = (uint8_t)((1u << UCSZ01) | (1u << UCSZ00)); /* 8N1 */
  UCSR0B = (uint8_t)((1u << RXEN0) | (1u << TXEN0) | (1u << RXCIE0));
}

/* Queues a whole frame; waits for room (a frame is at most PAMCTL_WIRE_MAX_FRAME bytes). */
static void uart_send(const uint8_t* p, uint8_t n) {
  for (uint8_t i = 0; i < n; ++i) {
    const uint8_t next = (uint8_t)((g_tx_head + 1u) % TX_SIZE);
    while (next == g_tx_tail) {
    }
    g_tx[g_tx_head] = p[i];
    g_tx_head = next;
    UCSR0B |= (uint8_t)(1u << UDRIE0);
  }
}

static int uart_read(uint8_t* b) {
  if (g_rx_head == g_rx_tail) return 0;
  *b = g_rx[g_rx_tail];
  g_rx_tail = (uint8_t)((g_rx_tail + 1u) % RX_SIZE);
  return 1;
}

/* ---- ADC and PWM ----------------------------------------------------------------------- */
static void adc_init(void) {
  ADMUX = (uint8_t)(1u << REFS0);                                      /* AVcc reference */
  ADCSRA = (uint8_t)((1u << ADEN) | (1u << ADPS2) | (1u << ADPS1) | (1u << ADPS0)); /* /128 */
}

static uint16_t adc_read(uint8_t channel) {
  ADMUX = (uint8_t)((1u << REFS0) | (channel & 0x07u));
  ADCSRA |= (uint8_t)(1u << ADSC);
  while (ADCSRA & (1u << ADSC)) {
  }
  return ADC;
}

static void pwm_init(void) {
  DDRB |= (uint8_t)(1u << PB1);                                /* OC1A */
  TCCR1A = (uint8_t)((1u << COM1A1) | (1u << WGM11) | (1u << WGM10)); /* fast PWM, 10 bit */
  TCCR1B = (uint8_t)((1u << WGM12) | (1u << CS10));            /* no prescaler: 15.6 kHz */
  OCR1A = 0;
}

static void tick_init(void) {
  TCCR0A = (uint8_t)(1u << WGM01);                 /* CTC */
  TCCR0B = (uint8_t)((1u << CS01) | (1u << CS00)); /* /64 */
  OCR0A = (uint8_t)(F_CPU / 64u / 1000u - 1u);     /* 1 kHz */
  TIMSK0 = (uint8_t)(1u << OCIE0A);
}

/* ---- the protocol ---------------------------------------------------------------------- */
static uint16_t g_seq;
static uint16_t g_period_ms = DEFAULT_PERIOD_MS;
static uint16_t g_watchdog_ms = DEFAULT_WATCHDOG_MS;
static uint8_t g_vented = 1;    /* no valid setpoint yet */
static uint8_t g_rx_errors;     /* a bad frame since the last sample */
static struct pamctl_wire_seq g_pc_seq; /* the PC's sequence numbers (wire.h's rule) */
static uint32_t g_last_setpoint_ms;
static uint16_t g_applied_seq; /* the last SETPOINT applied, when g_has_applied */
static uint8_t g_has_applied;

static void send(uint8_t type, const uint8_t* payload, uint8_t n) {
  uint8_t frame[PAMCTL_WIRE_MAX_FRAME];
  const size_t len =
      pamctl_wire_frame_version(PAMCTL_BOARD_WIRE_VERSION, type, g_seq++, payload, n, frame);
  uart_send(frame, (uint8_t)len);
}

static void send_hello(void) {
  uint8_t p[PAMCTL_WIRE_HELLO_FIXED + PAMCTL_BOARD_CHANNELS];
  p[0] = FW_MAJOR;
  p[1] = FW_MINOR;
  p[2] = FW_PATCH;
  pamctl_wire_put16(p + 3, (uint16_t)(1000u / g_period_ms));
  pamctl_wire_put16(p + 5, g_watchdog_ms);
  p[7] = 10; /* ADC bits */
  pamctl_wire_put16(p + 8, SETPOINT_MAX);
  p[10] = 0;
  p[11] = PAMCTL_BOARD_CHANNELS;
  for (uint8_t c = 0; c < PAMCTL_BOARD_CHANNELS; ++c) p[PAMCTL_WIRE_HELLO_FIXED + c] = kChannelIds[c];
  send(PAMCTL_WIRE_HELLO, p, sizeof p);
}

static void send_sample(uint32_t t_ms, uint8_t flags) {
  uint8_t p[WIRE_FIXED + 2u * PAMCTL_BOARD_CHANNELS];
  pamctl_wire_put32(p, t_ms * 1000u);
  if (PAMCTL_BOARD_WIRE_VERSION >= 2 && g_has_applied) flags |= PAMCTL_WIRE_FLAG_APPLIED;
  p[4] = flags;
  p[5] = PAMCTL_BOARD_CHANNELS;
  if (PAMCTL_BOARD_WIRE_VERSION >= 2) pamctl_wire_put16(p + 6, g_applied_seq);
  for (uint8_t c = 0; c < PAMCTL_BOARD_CHANNELS; ++c)
    pamctl_wire_put16(p + WIRE_FIXED + 2u * c, adc_read(c));
  send(PAMCTL_WIRE_SAMPLE, p, sizeof p);
}

/* The PC's sequence (wire.h, as the PC checks the board's): a setpoint 1 ... 64 ahead of the
 * last accepted one is fresh; one that repeats, goes behind or jumps further ahead is not,
 * until the next one continues it (a PC that restarted without a CONFIG: one setpoint lost). */
static int fresh_pc_seq(uint16_t seq) {
  uint16_t lost;
  const int verdict = pamctl_wire_seq_check(&g_pc_seq, seq, &lost);
  return verdict == PAMCTL_WIRE_SEQ_NEXT || verdict == PAMCTL_WIRE_SEQ_RESYNC;
}

static void handle_frame(const uint8_t* cobs, uint8_t n) {
  uint8_t packet[PAMCTL_WIRE_MAX_PACKET];
  uint8_t version, type;
  uint16_t seq;
  size_t plen;
  const uint8_t accept = (uint8_t)(1u << (PAMCTL_BOARD_WIRE_VERSION - 1u));
  if (pamctl_wire_unpack(cobs, n, accept, packet, &version, &type, &seq, &plen) != PAMCTL_WIRE_OK) {
    g_rx_errors = 1;
    return;
  }
  const uint8_t* p = packet + PAMCTL_WIRE_HEADER;
  if (type == PAMCTL_WIRE_CONFIG) {
    const uint16_t rate = pamctl_wire_get16(p), watchdog = pamctl_wire_get16(p + 2);
    if (rate >= 1u && rate <= 1000u) {
      g_period_ms = (uint16_t)((1000u + rate / 2u) / rate); /* the nearest divisor of 1 kHz */
      if (g_period_ms == 0) g_period_ms = 1;
    }
    if (watchdog >= 1u) g_watchdog_ms = watchdog;
    pamctl_wire_seq_restart(&g_pc_seq, seq); /* a (re)started PC counts from its CONFIG */
    g_has_applied = 0;                       /* and its setpoints from there */
    send_hello();
    return;
  }
  if (type != PAMCTL_WIRE_SETPOINT || !fresh_pc_seq(seq)) {
    g_rx_errors = 1;
    return;
  }
  const uint16_t counts = pamctl_wire_get16(p);
  if (counts > SETPOINT_MAX) { /* out of range: not acted on */
    g_rx_errors = 1;
    return;
  }
  OCR1A = counts;
  g_applied_seq = seq;
  g_has_applied = 1;
  g_vented = 0;
  g_last_setpoint_ms = now_ms();
}

int main(void) {
  static uint8_t frame[PAMCTL_WIRE_MAX_FRAME];
  uint8_t len = 0, too_long = 0, fresh_boot = 1;
  uart_init();
  adc_init();
  pwm_init();
  tick_init();
  sei();
  send_hello();
  uint32_t next_sample = now_ms() + g_period_ms;
  for (;;) {
    uint8_t b;
    while (uart_read(&b)) {
      if (b != 0) {
        if (len < sizeof frame)
          frame[len++] = b;
        else
          too_long = 1;
        continue;
      }
      if (too_long)
        g_rx_errors = 1;
      else if (len > 0)
        handle_frame(frame, len);
      len = 0;
      too_long = 0;
    }
    const uint32_t t = now_ms();
    if (!g_vented && (uint32_t)(t - g_last_setpoint_ms) >= g_watchdog_ms) {
      OCR1A = 0; /* vent: no valid command for the watchdog time */
      g_vented = 1;
    }
    if ((int32_t)(t - next_sample) >= 0) {
      uint8_t flags = 0;
      if (g_vented) flags |= PAMCTL_WIRE_FLAG_VENTED;
      if ((int32_t)(t - next_sample) >= (int32_t)g_period_ms) flags |= PAMCTL_WIRE_FLAG_ADC_OVERRUN;
      if (g_rx_errors || g_rx_overflow) flags |= PAMCTL_WIRE_FLAG_RX_ERRORS;
      if (fresh_boot) flags |= PAMCTL_WIRE_FLAG_FRESH_BOOT;
      g_rx_errors = 0;
      g_rx_overflow = 0;
      fresh_boot = 0;
      send_sample(t, flags);
      next_sample += g_period_ms;
      if ((int32_t)(t - next_sample) >= 0) next_sample = t + g_period_ms; /* fell behind */
    }
  }
}
