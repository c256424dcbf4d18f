// SPDX-License-Identifier: MIT
// The emulator on its own, through the plain C API an AVR emulator harness uses: byte-level I2C,
// register pointer kept across transactions, INT pin, histogram file feed, fault injection and the
// transaction hook.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>

#include "tmf8820_emulator.h"
#include "tmf8820_emulator_c.h"

namespace {
void writeBytes(tmf8820_emu* e, std::initializer_list<uint8_t> bytes) {
  REQUIRE(tmf8820_emu_i2c_start(e, 0x41, 0) == 1);
  for (uint8_t b : bytes) REQUIRE(tmf8820_emu_i2c_write(e, b) == 1);
  tmf8820_emu_i2c_stop(e);
}
uint8_t readByte(tmf8820_emu* e) {
  REQUIRE(tmf8820_emu_i2c_start(e, 0x41, 1) == 1);
  const uint8_t v = tmf8820_emu_i2c_read(e);
  tmf8820_emu_i2c_stop(e);
  return v;
}
void hookCount(void* user, uint32_t bytes, bool) { *static_cast<uint32_t*>(user) += bytes; }
}  // namespace

TEST_CASE("C API: wake the bootloader byte by byte, with the stale first ENABLE read") {
  tmf8820_emu* e = tmf8820_emu_new();
  CHECK(tmf8820_emu_i2c_start(e, 0x42, 0) == 0);  // wrong address: NACK
  tmf8820_emu_i2c_stop(e);
  writeBytes(e, {0xE0, 0x01});  // pon
  tmf8820_emu_advance_us(e, 5000);
  writeBytes(e, {0xE0});        // set the pointer only
  CHECK(readByte(e) == 0x00);   // stale: the value before the write
  writeBytes(e, {0xE0});
  CHECK(readByte(e) == 0x41);   // bootloader ready
  writeBytes(e, {0x00});
  CHECK(readByte(e) == 0x80);   // APPID bootloader
  CHECK(readByte(e) == 0x29);   // pointer auto-incremented and kept: MINOR
  tmf8820_emu_free(e);
}

TEST_CASE("C API: NACK injection, power off, and the INT pin") {
  tmf8820_emu* e = tmf8820_emu_new();
  tmf8820_emu_nack_next(e, 2, 1);
  CHECK(tmf8820_emu_i2c_start(e, 0x41, 1) == 1);  // let one pass
  tmf8820_emu_i2c_stop(e);
  CHECK(tmf8820_emu_i2c_start(e, 0x41, 1) == 0);
  tmf8820_emu_i2c_stop(e);
  CHECK(tmf8820_emu_i2c_start(e, 0x41, 1) == 0);
  tmf8820_emu_i2c_stop(e);
  CHECK(tmf8820_emu_i2c_start(e, 0x41, 1) == 1);
  tmf8820_emu_i2c_stop(e);
  tmf8820_emu_power_off(e);
  CHECK(tmf8820_emu_i2c_start(e, 0x41, 1) == 0);
  tmf8820_emu_i2c_stop(e);
  CHECK(tmf8820_emu_int_asserted(e) == 0);
  CHECK(tmf8820_emu_app_running(e) == 0);
  tmf8820_emu_free(e);
}

TEST_CASE("histogram file: loaded frames are replayed in a loop; malformed files are refused") {
  const std::string good = "/tmp/tofprox_emu_hist_good.txt";
  FILE* f = std::fopen(good.c_str(), "w");
  REQUIRE(f);
  std::fprintf(f, "# two frames\n");
  for (int frame = 0; frame < 2; ++frame)
    for (int c = 0; c < 10; ++c) {
      for (int b = 0; b < 128; ++b) std::fprintf(f, "%s%d", b ? "," : "", frame * 100000 + c * 1000 + b);
      std::fprintf(f, "\n");
    }
  std::fclose(f);
  tmf8820emu::Emulator emu;
  std::string err;
  REQUIRE(emu.loadHistogramFile(good.c_str(), &err));
  uint32_t counts[10][128];
  emu.histogramFor(1, counts);
  CHECK(counts[3][7] == 103007u);
  emu.histogramFor(2, counts);  // wraps to frame 0
  CHECK(counts[3][7] == 3007u);

  const std::string bad = "/tmp/tofprox_emu_hist_bad.txt";
  f = std::fopen(bad.c_str(), "w");
  REQUIRE(f);
  std::fprintf(f, "1 2 3\n");
  std::fclose(f);
  char why[128] = {};
  tmf8820_emu* e = tmf8820_emu_new();
  CHECK(tmf8820_emu_load_histogram_file(e, bad.c_str(), why, sizeof(why)) == 0);
  CHECK(std::string(why).find("128") != std::string::npos);
  CHECK(tmf8820_emu_load_histogram_file(e, "/nonexistent/x.txt", why, sizeof(why)) == 0);
  CHECK(std::string(why).find("cannot open") != std::string::npos);
  tmf8820_emu_free(e);
  std::remove(good.c_str());
  std::remove(bad.c_str());
}

TEST_CASE("transaction hook sees every byte on the wire") {
  tmf8820emu::Emulator emu;
  emu.powerOn();
  uint32_t bytes = 0;
  emu.setTransactionHook(hookCount, &bytes);
  const uint8_t w[] = {0xE0, 0x01};
  REQUIRE(emu.write(0x41, w, 2));
  uint8_t r[4];
  REQUIRE(emu.read(0x41, r, 4));
  CHECK(bytes == 3u + 5u);  // address byte + data, per transaction
  CHECK(emu.stats().bytes_written == 2);
  CHECK(emu.stats().bytes_read == 4);
}
