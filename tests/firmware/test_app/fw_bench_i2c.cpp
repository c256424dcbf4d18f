// SPDX-License-Identifier: MIT
// Frame-rate budget benchmark (not a test): runs the real app + driver on the emulated TMF8820 and
// prints, per measurement, the I2C bytes and bus time at 400 kHz and 1 MHz next to the USB bytes,
// for a few trims. Baseline in the same run: the legacy UW CSV stream (30 `#Raw` lines + `#Obj`)
// of the same histograms, and the ideal I2C payload (30 x 135 + 132 bytes, no addressing).
//
//   make -C tests/firmware && build/tests-firmware/bin/fw_bench_i2c
//   (python tools/bench_firmware_i2c.py builds and runs it)
#ifndef PIO_UNIT_TESTING  // a helper program (Makefile), not part of `pio test -e native`
#include <cstdio>
#include <string>

#include "app_rig.h"

namespace {

struct Trim {
  const char* name;
  uint8_t first_bin, last_bin;
  uint16_t mask;
};

// Bytes of the legacy UW CSV stream for one measurement of `counts` (tmf8820.md §14).
size_t legacyCsvBytes(const uint32_t counts[tmf8820emu::kChannels][tmf8820emu::kBins]) {
  size_t n = 0;
  for (int p = 0; p < 30; ++p) {
    std::string line = "#Raw,65," + std::to_string(p);
    for (int b = 0; b < 128; ++b) line += "," + std::to_string((counts[p % 10][b] >> (8 * (p / 10))) & 0xFF);
    n += line.size() + 1;
  }
  return n + 78 * 5;  // #Obj line: 78 short fields (rough; distances and confidences)
}

}  // namespace

int main() {
  const Trim trims[] = {
      {"default: bins 1-80, centre zone (ch 5)", 1, 80, 1u << 5},
      {"bins 1-80, channels 0-4", 1, 80, 0x01F},
      {"bins 1-40, all 10 channels", 1, 40, 0x3FF},
  };
  const uint32_t rates[] = {400000, 1000000};
  const int frames = 5;
  std::printf("tofprox firmware I2C/USB budget per measurement (emulated TMF8820, Wire 32-byte pieces)\n");
  std::printf("frame time = ranging + I2C bus time + poll delays on the emulator; AVR CPU time and USB transfer are NOT included\n");
  std::printf("ideal I2C payload (30 x 135 + 132 B, no address/INT traffic): %d B = %.1f ms at 400 kHz, %.1f ms at 1 MHz\n",
              30 * 135 + 132, (30 * 135 + 132) * 9 / 400.0, (30 * 135 + 132) * 9 / 1000.0);
  for (const Trim& t : trims) {
    for (uint32_t hz : rates) {
      AppRig rig;
      rig.boot();
      tofproto::ConfigureMsg m = tofproto::makeConfigure();
      m.first_bin = t.first_bin;
      m.last_bin = t.last_bin;
      m.channel_mask = t.mask;
      m.kilo_iterations = 50;  // short ranging, so INT polling adds little
      m.i2c_khz = static_cast<uint16_t>(hz / 1000);
      rig.configure(m);
      rig.start(0);
      rig.app->poll();  // first frame includes MEASURE latency
      rig.take();
      rig.bus.resetStats();
      const size_t usb0 = rig.out.bytes.size();
      const uint64_t t0 = rig.clock.nowUs();
      for (int f = 0; f < frames; ++f) rig.app->poll();
      const tmf8820emu::BusStats& s = rig.bus.stats();
      const double bytes = static_cast<double>(s.bytes) / frames;
      const double bus_ms = static_cast<double>(s.bits) / frames / (hz / 1000.0);
      const double usb = static_cast<double>(rig.out.bytes.size() - usb0) / frames;
      const double frame_ms = static_cast<double>(rig.clock.nowUs() - t0) / frames / 1000.0;
      uint32_t fed[tmf8820emu::kChannels][tmf8820emu::kBins];
      rig.emu.histogramFor(1, fed);
      std::printf("%-40s %4u kHz: I2C %6.0f B/frame (%4.0f transactions), bus %6.1f ms/frame; "
                  "USB %5.0f B/frame (legacy CSV %5zu B); emulated frame time %6.1f ms (%.1f FPS, ranging 6.1 ms)\n",
                  t.name, hz / 1000, bytes, static_cast<double>(s.transactions) / frames, bus_ms, usb,
                  legacyCsvBytes(fed), frame_ms, 1000.0 / frame_ms);
    }
  }
  return 0;
}
#endif  // PIO_UNIT_TESTING
