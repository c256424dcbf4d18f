// SPDX-License-Identifier: MIT
#pragma once
// Hardware the app needs besides I2C and the clock (tmf8820_bus.h): persistent storage (EEPROM
// on the board) and control of the I2C clock rate. main.cpp implements them on Arduino; tests
// implement them in memory.

#include <stdint.h>

namespace tofapp {

/// Byte-addressed non-volatile storage.
class Storage {
 public:
  /// Size in bytes.
  virtual uint16_t size() const = 0;
  virtual void read(uint16_t addr, uint8_t* data, uint16_t len) = 0;
  /// Write (EEPROM: only bytes that differ need a write cycle).
  virtual void write(uint16_t addr, const uint8_t* data, uint16_t len) = 0;

 protected:
  ~Storage() = default;
};

/// Sets the I2C SCL rate.
class BusSpeed {
 public:
  virtual void setI2cKhz(uint16_t khz) = 0;

 protected:
  ~BusSpeed() = default;
};

}  // namespace tofapp
