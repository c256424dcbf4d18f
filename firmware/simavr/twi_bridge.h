// SPDX-License-Identifier: MIT
#pragma once
// simavr TWI (I2C master) <-> emulated TMF8820 (firmware/emulator/tmf8820_emulator_c.h).
// The emulated chip's clock follows simavr's cycle counter, never wall time.

#include <stdint.h>

#include "sim_avr.h"
#include "tmf8820_emulator_c.h"

/// Bus traffic seen by the bridge (all addresses, ACKed or not).
struct TwiCounters {
  uint64_t starts = 0;      ///< START and repeated START conditions (one address byte each)
  uint64_t stops = 0;
  uint64_t data_bytes = 0;  ///< data bytes written or read after the address byte
  uint64_t nacks = 0;       ///< address or data bytes the emulated chip did not ACK
};

class TwiBridge {
 public:
  TwiBridge(avr_t* avr, tmf8820_emu* emu);
  /// Connect to TWI port '0' of the AVR (ATmega32U4: the only one).
  void attach();
  /// Advance the emulated chip to the AVR's current cycle.
  void syncTime();
  const TwiCounters& counters() const { return counters_; }

 private:
  static void onMessage(struct avr_irq_t* irq, uint32_t value, void* param);
  void handle(uint32_t value);
  void reply(uint8_t msg, uint8_t addr, uint8_t data);

  avr_t* avr_;
  tmf8820_emu* emu_;
  avr_irq_t* irq_;  // [0] = to the AVR (TWI_IRQ_INPUT), [1] = from the AVR (TWI_IRQ_OUTPUT)
  bool selected_ = false;
  uint64_t synced_us_ = 0;
  TwiCounters counters_;
};
