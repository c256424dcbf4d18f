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
  /// 1-byte reads of INT_STATUS (0xE1) that found no interrupt: the firmware waiting for the
  /// sensor, not moving data (each: write of the register byte, repeated START, 1-byte read).
  uint64_t idle_polls = 0;
  /// AVR cycles from the start of each idle poll to the next START: time spent waiting for the
  /// sensor (the poll itself, the poll interval and the loop around it).
  uint64_t wait_cycles = 0;
  /// Read transactions of >= 16 bytes: AVR cycles from START to the end, and their bytes. Their
  /// ratio is simavr's effective time per byte (its TWI model plus Wire's interrupt handler).
  uint64_t bulk_read_cycles = 0;
  uint64_t bulk_read_bytes = 0;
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
  bool reading_ = false;
  bool first_write_byte_ = false;
  uint8_t pointer_ = 0;        // register pointer set by the last write transaction
  uint32_t read_count_ = 0;    // bytes read in the current read transaction
  uint8_t last_read_ = 0;
  void endTransaction();
  uint64_t write_start_cycle_ = 0;
  uint64_t read_start_cycle_ = 0;  // START of the current write(-then-read) transaction
  uint64_t poll_start_cycle_ = 0;
  bool after_idle_poll_ = false;
  uint64_t synced_us_ = 0;
  TwiCounters counters_;
};
