// SPDX-License-Identifier: MIT
#pragma once
// What the firmware keeps in EEPROM: the boot counter and one stored factory calibration.
//
// Layout (little-endian):
//   0x00  u16 magic 0x7B01, u32 boot counter, u32 CRC-32 of the 6 bytes before
//   0x10  calibration record: u32 magic 'TPC1', u32 sensor serial, u8 SPAD map, u8 range mode
//         (1 = short), 188 bytes calibration payload, u32 CRC-32 of everything before in the
//         record
// A record with a wrong magic or CRC reads as absent (a fresh EEPROM is 0xFF).

#include <stdint.h>

#include "app_ports.h"
#include "tmf8820_regs.h"

namespace tofapp {

constexpr uint16_t kBootRecordAddr = 0x00;
constexpr uint16_t kCalRecordAddr = 0x10;
constexpr uint16_t kCalRecordBytes = 4 + 4 + 1 + 1 + tmf8820::kCalibrationBytes + 4;

/// Increment the boot counter and return the new value (1 on a fresh EEPROM).
uint32_t bumpBootCounter(Storage& storage);

/// Read the stored calibration into `out` if it exists and matches serial, map and range.
bool loadStoredCalibration(Storage& storage, uint32_t serial, uint8_t spad_map, uint8_t range_mode,
                           uint8_t out[tmf8820::kCalibrationBytes]);

/// Store a calibration for (serial, map, range).
void storeCalibration(Storage& storage, uint32_t serial, uint8_t spad_map, uint8_t range_mode,
                      const uint8_t cal[tmf8820::kCalibrationBytes]);

}  // namespace tofapp
