// SPDX-License-Identifier: MIT
#include "emulated_bus.h"

namespace tmf8820emu {

using tmf8820::I2cStatus;

void SimClock::advanceUs(double us) {
  frac_us_ += us;
  const uint64_t whole = static_cast<uint64_t>(frac_us_);
  frac_us_ -= static_cast<double>(whole);
  if (whole == 0) return;
  now_us_ += whole;
  uint64_t left = whole;
  while (left > 0) {  // the emulator takes 32-bit steps
    const uint32_t step = left > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<uint32_t>(left);
    emu_.advance(step);
    left -= step;
  }
}

void EmulatedBus::failNext(I2cStatus status, uint32_t count, uint32_t after) {
  fail_status_ = status;
  fail_count_ = count;
  fail_after_ = after;
}

bool EmulatedBus::injected(I2cStatus& out) {
  if (fail_count_ == 0) return false;
  if (fail_after_ > 0) {
    --fail_after_;
    return false;
  }
  --fail_count_;
  ++stats_.injected_failures;
  out = fail_status_;
  // A timed-out transaction still occupies the bus (Wire's default timeout is 25 ms).
  clock_.advanceUs(fail_status_ == I2cStatus::kTimeout ? 25000.0 : 20.0);
  return true;
}

void EmulatedBus::account(uint32_t bytes, uint32_t extra_bits) {
  ++stats_.transactions;
  stats_.bytes += bytes;
  const uint32_t bits = bytes * 9u + extra_bits;
  stats_.bits += bits;
  clock_.advanceUs(static_cast<double>(bits) * 1e6 / static_cast<double>(scl_hz_));
}

I2cStatus EmulatedBus::write(uint8_t addr7, const uint8_t* data, uint8_t len) {
  I2cStatus st;
  if (injected(st)) return st;
  if (len > max_transfer_) return I2cStatus::kBusError;  // Wire would refuse it too
  bool ok = emu_.i2cStart(addr7, false);
  uint32_t sent = 1;
  for (uint8_t i = 0; ok && i < len; ++i, ++sent) ok = emu_.i2cWriteByte(data[i]);
  emu_.i2cStop();
  account(sent, 2);
  return ok ? I2cStatus::kOk : I2cStatus::kNack;
}

I2cStatus EmulatedBus::read(uint8_t addr7, uint8_t* data, uint8_t len) {
  I2cStatus st;
  if (injected(st)) return st;
  if (len > max_transfer_) return I2cStatus::kBusError;
  const bool ok = emu_.i2cStart(addr7, true);
  for (uint8_t i = 0; ok && i < len; ++i) data[i] = emu_.i2cReadByte();
  emu_.i2cStop();
  account(ok ? 1u + len : 1u, 2);
  return ok ? I2cStatus::kOk : I2cStatus::kNack;
}

I2cStatus EmulatedBus::writeThenRead(uint8_t addr7, const uint8_t* wdata, uint8_t wlen, uint8_t* rdata,
                                     uint8_t rlen) {
  I2cStatus st;
  if (injected(st)) return st;
  if (wlen > max_transfer_ || rlen > max_transfer_) return I2cStatus::kBusError;
  bool ok = emu_.i2cStart(addr7, false);
  uint32_t bytes = 1;
  for (uint8_t i = 0; ok && i < wlen; ++i, ++bytes) ok = emu_.i2cWriteByte(wdata[i]);
  if (ok) {
    ok = emu_.i2cStart(addr7, true);  // repeated START
    ++bytes;
    for (uint8_t i = 0; ok && i < rlen; ++i, ++bytes) rdata[i] = emu_.i2cReadByte();
  }
  emu_.i2cStop();
  account(bytes, 3);
  return ok ? I2cStatus::kOk : I2cStatus::kNack;
}

}  // namespace tmf8820emu
