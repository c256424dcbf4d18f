// SPDX-License-Identifier: MIT
#include "crc32.h"

namespace tofproto {

uint32_t crc32Update(uint32_t reg, uint8_t byte) {
  reg ^= byte;
  for (uint8_t bit = 0; bit < 8; ++bit) {
    // Branch-free: subtracting (reg & 1) from 0 gives an all-ones mask when the low bit is set.
    reg = (reg >> 1) ^ (0xEDB88320UL & (0UL - (reg & 1UL)));
  }
  return reg;
}

uint32_t crc32Update(uint32_t reg, const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; ++i) reg = crc32Update(reg, data[i]);
  return reg;
}

}  // namespace tofproto
