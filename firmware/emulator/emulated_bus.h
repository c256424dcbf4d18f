// SPDX-License-Identifier: MIT
#pragma once
// Host-side glue: the driver's I2cBus and Clock interfaces on top of the emulator, with one
// simulated time base. Every transaction costs its bus time at the configured SCL rate
// (9 bits per byte + START/STOP), so polling loops advance time and the bench can report bus
// time per frame.

#include <stdint.h>

#include "tmf8820_bus.h"
#include "tmf8820_emulator.h"

namespace tmf8820emu {

/// Simulated µs clock; delays and bus time advance the emulator with it.
class SimClock : public tmf8820::Clock {
 public:
  explicit SimClock(Emulator& emu) : emu_(emu) {}
  uint32_t micros() override { return static_cast<uint32_t>(now_us_); }
  void delayMicros(uint32_t us) override { advanceUs(us); }
  void advanceUs(double us);
  uint64_t nowUs() const { return now_us_; }
  /// Start the clock at `us` (e.g. just below 2^32 to test the wrap-around).
  void setNowUs(uint64_t us) { now_us_ = us; }

 private:
  Emulator& emu_;
  uint64_t now_us_ = 0;
  double frac_us_ = 0.0;
};

struct BusStats {
  uint32_t transactions = 0;
  uint32_t bytes = 0;          ///< all bytes on the wire incl. address bytes
  uint32_t bits = 0;           ///< incl. ACK bits, START, repeated START and STOP
  uint32_t injected_failures = 0;
};

class EmulatedBus : public tmf8820::I2cBus {
 public:
  EmulatedBus(Emulator& emu, SimClock& clock, uint32_t scl_hz = 400000, uint8_t max_transfer = 32)
      : emu_(emu), clock_(clock), scl_hz_(scl_hz), max_transfer_(max_transfer) {}

  uint8_t maxTransferBytes() const override { return max_transfer_; }
  tmf8820::I2cStatus write(uint8_t addr7, const uint8_t* data, uint8_t len) override;
  tmf8820::I2cStatus read(uint8_t addr7, uint8_t* data, uint8_t len) override;
  tmf8820::I2cStatus writeThenRead(uint8_t addr7, const uint8_t* wdata, uint8_t wlen, uint8_t* rdata,
                                   uint8_t rlen) override;

  /// Fail `count` transactions with `status` (e.g. kTimeout) after letting `after` pass.
  void failNext(tmf8820::I2cStatus status, uint32_t count, uint32_t after = 0);
  void setSclHz(uint32_t hz) { scl_hz_ = hz; }
  const BusStats& stats() const { return stats_; }
  void resetStats() { stats_ = BusStats(); }

 private:
  bool injected(tmf8820::I2cStatus& out);
  void account(uint32_t bytes, uint32_t extra_bits);

  Emulator& emu_;
  SimClock& clock_;
  uint32_t scl_hz_;
  uint8_t max_transfer_;
  BusStats stats_;
  tmf8820::I2cStatus fail_status_ = tmf8820::I2cStatus::kOk;
  uint32_t fail_count_ = 0, fail_after_ = 0;
};

}  // namespace tmf8820emu
