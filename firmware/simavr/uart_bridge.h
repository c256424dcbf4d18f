// SPDX-License-Identifier: MIT
#pragma once
// AVR UART <-> a pseudo-terminal, with back-pressure: when the host does not read, the bytes
// pile up and the harness stops running the AVR (so nothing is dropped, unlike simavr's
// uart_pty part, whose 512-byte fifo overflows because simavr is not throttled). The harness
// keeps the slave side open, so bytes written before the host opens the pty are only lost to
// the host's own input flush on open; the firmware is held until the host's first byte.

#include <stdint.h>

#include <deque>
#include <string>
#include <vector>

#include "sim_avr.h"
#include "twi_bridge.h"

/// Cycle stamps of frames the firmware sent, found by a tiny sniffer of the COBS stream.
struct SentFrame {
  uint8_t msg_id;
  uint64_t cycle;     ///< AVR cycle when the 0x00 delimiter left the UART
  uint64_t tx_bytes;  ///< UART bytes sent up to and including this frame
  TwiCounters twi;    ///< I2C counters at that moment
};

class UartBridge {
 public:
  /// `rx_enable_reg`/`rx_enable_bit`: the UCSRnB register and RXENn bit (ATmega32U4 UART1:
  /// 0xC9, bit 4). Host bytes wait in the bridge until the firmware has enabled its receiver, so
  /// a command sent while the board boots is not dropped by a UART that is still off.
  UartBridge(avr_t* avr, char uart, uint16_t rx_enable_reg, uint8_t rx_enable_bit);
  /// Open the pty and connect it; returns false (and sets *error) on failure.
  bool open(const std::string& link_path, std::string* error);
  /// Move bytes between the pty and the AVR. wait_ms > 0 blocks in poll() up to that long.
  void service(int wait_ms);
  /// Called after avr_reset(): silence simavr's own stdout dump of this UART again.
  void afterReset();
  /// Bytes not yet accepted by the pty (host not reading).
  size_t backlog() const { return out_.size(); }
  bool hostSpoke() const { return rx_total_ > 0; }
  const std::string& slaveName() const { return slave_name_; }
  uint64_t txTotal() const { return tx_total_; }
  uint64_t rxTotal() const { return rx_total_; }
  /// I2C counters to stamp each sent frame with (optional).
  void stampWith(const TwiCounters* twi) { twi_ = twi; }
  /// Frames completed since the last call.
  std::vector<SentFrame> takeFrames();

 private:
  static void onOutput(struct avr_irq_t* irq, uint32_t value, void* param);
  static void onXon(struct avr_irq_t* irq, uint32_t value, void* param);
  static void onXoff(struct avr_irq_t* irq, uint32_t value, void* param);
  void feedAvr();
  void sniff(uint8_t b);

  avr_t* avr_;
  char uart_;
  uint16_t rx_enable_reg_;
  uint8_t rx_enable_bit_;
  int master_ = -1, slave_ = -1;
  std::string slave_name_;
  avr_irq_t* irq_;  // [0] bytes to the AVR, [1] bytes from the AVR
  bool xon_ = true;
  std::deque<uint8_t> out_, in_;
  uint64_t tx_total_ = 0, rx_total_ = 0;
  // sniffer state: position in the current COBS frame
  uint32_t frame_pos_ = 0;
  uint8_t frame_id_ = 0;
  std::vector<SentFrame> frames_;
  const TwiCounters* twi_ = nullptr;
};
