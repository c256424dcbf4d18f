// SPDX-License-Identifier: MIT
#pragma once
// Made-up firmware image for tests (never an ams image): deterministic bytes with the
// `09 12 56 34` + LE length pattern at 0x24 that every public image has (tmf8820.md §5.4).
// tools/ams_image.py --synthetic writes the same bytes for a given size and seed.

#include <stddef.h>
#include <stdint.h>

#include <vector>

namespace tmf8820emu {

inline std::vector<uint8_t> syntheticImage(size_t size = 2600, uint32_t seed = 1) {
  std::vector<uint8_t> img(size);
  uint32_t x = seed;
  for (size_t i = 0; i < size; ++i) {
    x = x * 1103515245u + 12345u;
    img[i] = static_cast<uint8_t>(x >> 16);
  }
  if (size >= 0x2C) {
    const uint8_t marker[4] = {0x09, 0x12, 0x56, 0x34};
    for (int i = 0; i < 4; ++i) img[0x24 + i] = marker[i];
    for (int i = 0; i < 4; ++i) img[0x28 + i] = static_cast<uint8_t>(static_cast<uint32_t>(size) >> (8 * i));
  }
  return img;
}

}  // namespace tmf8820emu
