// SPDX-License-Identifier: MIT
#pragma once
// The two small hardware interfaces the portable firmware libraries depend on: an I2C bus and a
// microsecond clock. firmware/src/main.cpp implements them on Arduino (Wire, micros()); host
// tests implement them on the emulated TMF8820 and a simulated clock.

#include <stdint.h>

namespace tmf8820 {

/// Result of one I2C transaction.
enum class I2cStatus : uint8_t {
  kOk = 0,
  kNack = 1,      ///< address or data byte not acknowledged
  kTimeout = 2,   ///< bus stuck / clock stretching too long
  kBusError = 3,  ///< anything else (arbitration lost, buffer too small, ...)
};

/// A 7-bit-addressed I2C master. Each call is one complete transaction (START ... STOP).
class I2cBus {
 public:
  /// Largest number of bytes a single write() (including the register byte) or read() may move.
  /// Arduino Wire has a 32-byte buffer.
  virtual uint8_t maxTransferBytes() const = 0;
  /// Write `len` bytes (normally: register address, then data).
  virtual I2cStatus write(uint8_t addr7, const uint8_t* data, uint8_t len) = 0;
  /// Read `len` bytes starting at the device's current register pointer.
  virtual I2cStatus read(uint8_t addr7, uint8_t* data, uint8_t len) = 0;
  /// Write `wlen` bytes, repeated START, read `rlen` bytes.
  virtual I2cStatus writeThenRead(uint8_t addr7, const uint8_t* wdata, uint8_t wlen, uint8_t* rdata,
                                  uint8_t rlen) = 0;

 protected:
  ~I2cBus() = default;
};

/// Monotonic microsecond clock (wraps at 2^32 µs ≈ 71.6 min; compare with unsigned differences).
class Clock {
 public:
  /// Current time in µs.
  virtual uint32_t micros() = 0;
  /// Busy-wait or sleep for `us` µs.
  virtual void delayMicros(uint32_t us) = 0;

 protected:
  ~Clock() = default;
};

}  // namespace tmf8820
