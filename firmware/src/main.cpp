// SPDX-License-Identifier: MIT
// Arduino glue only: Wire (I2C), USB Serial (Serial1 under FW_SIM for simavr), EEPROM, micros()
// -> the portable libs in firmware/lib. All behaviour lives in tofapp::App.
#include <Arduino.h>
#include <EEPROM.h>
#include <Wire.h>

#include "tmf8820_bus.h"
#include "tmf8820_image.h"
#include "tofprox_app.h"

#ifdef FW_SIM
#define HOST_SERIAL Serial1  // simavr has no USB CDC; UART1 is attached to a pty (toolchain.md §6)
#else
#define HOST_SERIAL Serial   // USB CDC: the baud rate is ignored (never open the port at 1200!)
#endif

#ifndef TOFPROX_I2C_HZ
#define TOFPROX_I2C_HZ 400000UL
#endif
#ifndef TOFPROX_SERIAL_BAUD
#define TOFPROX_SERIAL_BAUD 1000000UL
#endif
#ifndef TOFPROX_I2C_TIMEOUT_US
#define TOFPROX_I2C_TIMEOUT_US 25000UL
#endif

namespace {

using tmf8820::I2cStatus;

class WireBus : public tmf8820::I2cBus {
 public:
  uint8_t maxTransferBytes() const override { return BUFFER_LENGTH; }  // 32 on AVR
  I2cStatus write(uint8_t addr7, const uint8_t* data, uint8_t len) override {
    Wire.beginTransmission(addr7);
    Wire.write(data, len);
    return fromWire(Wire.endTransmission(true));
  }
  I2cStatus read(uint8_t addr7, uint8_t* data, uint8_t len) override {
    return receive(addr7, data, len);
  }
  I2cStatus writeThenRead(uint8_t addr7, const uint8_t* wdata, uint8_t wlen, uint8_t* rdata,
                          uint8_t rlen) override {
    Wire.beginTransmission(addr7);
    Wire.write(wdata, wlen);
    const I2cStatus s = fromWire(Wire.endTransmission(false));  // repeated START
    if (s != I2cStatus::kOk) return s;
    return receive(addr7, rdata, rlen);
  }

 private:
  static I2cStatus fromWire(uint8_t r) {
    switch (r) {
      case 0: return I2cStatus::kOk;
      case 2: case 3: return I2cStatus::kNack;  // address / data NACK
      case 5: Wire.clearWireTimeoutFlag(); return I2cStatus::kTimeout;
      default: return I2cStatus::kBusError;     // 1 = too long for the buffer, 4 = other
    }
  }
  static I2cStatus receive(uint8_t addr7, uint8_t* data, uint8_t len) {
    const uint8_t n = Wire.requestFrom(addr7, len, static_cast<uint8_t>(true));
    if (Wire.getWireTimeoutFlag()) {
      Wire.clearWireTimeoutFlag();
      return I2cStatus::kTimeout;
    }
    if (n != len) return I2cStatus::kNack;
    for (uint8_t i = 0; i < len; ++i) data[i] = static_cast<uint8_t>(Wire.read());
    return I2cStatus::kOk;
  }
};

class ArduinoClock : public tmf8820::Clock {
 public:
  uint32_t micros() override { return ::micros(); }
  void delayMicros(uint32_t us) override {
    while (us > 10000u) {  // delayMicroseconds is exact only up to 16383 µs
      ::delay(10);
      us -= 10000u;
    }
    ::delayMicroseconds(static_cast<unsigned int>(us));
  }
};

class EepromStorage : public tofapp::Storage {
 public:
  uint16_t size() const override { return static_cast<uint16_t>(EEPROM.length()); }
  void read(uint16_t addr, uint8_t* data, uint16_t len) override {
    for (uint16_t i = 0; i < len; ++i) data[i] = EEPROM.read(addr + i);
  }
  void write(uint16_t addr, const uint8_t* data, uint16_t len) override {
    for (uint16_t i = 0; i < len; ++i) EEPROM.update(addr + i, data[i]);  // spares write cycles
  }
};

class SerialSink : public tofproto::ByteSink {
 public:
  void write(const uint8_t* data, size_t len) override { HOST_SERIAL.write(data, len); }
};

class WireSpeed : public tofapp::BusSpeed {
 public:
  void setI2cKhz(uint16_t khz) override { Wire.setClock(static_cast<uint32_t>(khz) * 1000UL); }
};

WireBus bus;
ArduinoClock clock_;
EepromStorage storage;
SerialSink sink;
WireSpeed speed;
tofapp::App app(bus, clock_, storage, sink, tmf8820::firmwareImage(), &speed);

}  // namespace

void setup() {
  HOST_SERIAL.begin(TOFPROX_SERIAL_BAUD);
  Wire.begin();
  Wire.setClock(TOFPROX_I2C_HZ);
  Wire.setWireTimeout(TOFPROX_I2C_TIMEOUT_US, true);  // a stuck bus returns an error, not a hang
  app.begin();
}

void loop() {
  uint8_t buf[16];
  uint8_t n = 0;
  while (n < sizeof(buf) && HOST_SERIAL.available() > 0) buf[n++] = static_cast<uint8_t>(HOST_SERIAL.read());
  if (n) app.feed(buf, n);
  app.poll();
}
