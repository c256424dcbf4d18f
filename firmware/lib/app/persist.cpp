// SPDX-License-Identifier: MIT
#include "persist.h"

#include "crc32.h"

namespace tofapp {

namespace {
constexpr uint16_t kBootMagic = 0x7B01;
constexpr uint32_t kCalMagic = 0x31435054u;  // "TPC1"

void putLe(uint8_t* p, uint32_t v, uint8_t n) {
  for (uint8_t i = 0; i < n; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
uint32_t getLe(const uint8_t* p, uint8_t n) {
  uint32_t v = 0;
  for (uint8_t i = 0; i < n; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}

}  // namespace

uint32_t bumpBootCounter(Storage& storage) {
  uint8_t rec[10];
  storage.read(kBootRecordAddr, rec, sizeof(rec));
  uint32_t count = 0;
  if (getLe(rec, 2) == kBootMagic && getLe(rec + 6, 4) == tofproto::crc32(rec, 6)) count = getLe(rec + 2, 4);
  ++count;
  putLe(rec, kBootMagic, 2);
  putLe(rec + 2, count, 4);
  putLe(rec + 6, tofproto::crc32(rec, 6), 4);
  storage.write(kBootRecordAddr, rec, sizeof(rec));
  return count;
}

bool loadStoredCalibration(Storage& storage, uint32_t serial, uint8_t spad_map, uint8_t range_mode,
                           uint8_t out[tmf8820::kCalibrationBytes]) {
  if (storage.size() < kCalRecordAddr + kCalRecordBytes) return false;
  uint8_t head[10];
  storage.read(kCalRecordAddr, head, sizeof(head));
  if (getLe(head, 4) != kCalMagic || getLe(head + 4, 4) != serial || head[8] != spad_map ||
      head[9] != range_mode) {
    return false;
  }
  uint8_t crc_b[4];
  storage.read(static_cast<uint16_t>(kCalRecordAddr + sizeof(head)), out, tmf8820::kCalibrationBytes);
  storage.read(static_cast<uint16_t>(kCalRecordAddr + kCalRecordBytes - 4), crc_b, 4);
  const uint32_t crc = tofproto::crc32Final(
      tofproto::crc32Update(tofproto::crc32Update(tofproto::kCrc32Init, head, sizeof(head)), out,
                            tmf8820::kCalibrationBytes));
  return crc == getLe(crc_b, 4);
}

void storeCalibration(Storage& storage, uint32_t serial, uint8_t spad_map, uint8_t range_mode,
                      const uint8_t cal[tmf8820::kCalibrationBytes]) {
  if (storage.size() < kCalRecordAddr + kCalRecordBytes) return;
  uint8_t head[10];
  putLe(head, kCalMagic, 4);
  putLe(head + 4, serial, 4);
  head[8] = spad_map;
  head[9] = range_mode;
  uint8_t crc_b[4];
  putLe(crc_b,
        tofproto::crc32Final(tofproto::crc32Update(
            tofproto::crc32Update(tofproto::kCrc32Init, head, sizeof(head)), cal, tmf8820::kCalibrationBytes)),
        4);
  storage.write(kCalRecordAddr, head, sizeof(head));
  storage.write(static_cast<uint16_t>(kCalRecordAddr + sizeof(head)), cal, tmf8820::kCalibrationBytes);
  storage.write(static_cast<uint16_t>(kCalRecordAddr + kCalRecordBytes - 4), crc_b, 4);
}

}  // namespace tofapp
