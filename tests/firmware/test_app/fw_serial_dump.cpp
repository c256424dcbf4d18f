// SPDX-License-Identifier: MIT
// Host program: the real app + driver on the emulated TMF8820. Reads the host->device command
// bytes from a file, feeds histograms from a file, runs `--polls` app steps and writes every
// byte the firmware would put on the USB serial port to stdout. Used by
// tests/host/test_firmware_serial_decode.py (Python decodes the bytes with tofprox.protocol).
//
//   fw_serial_dump --histograms H.txt --commands C.bin --polls N > serial.bin
#ifndef PIO_UNIT_TESTING  // a helper program (Makefile), not part of `pio test -e native`
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "app_rig.h"

int main(int argc, char** argv) {
  const char* hist_path = nullptr;
  const char* cmd_path = nullptr;
  long polls = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--histograms")) hist_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--commands")) cmd_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--polls")) polls = std::strtol(argv[i + 1], nullptr, 10);
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (!cmd_path) {
    std::fprintf(stderr, "usage: fw_serial_dump [--histograms FILE] --commands FILE [--polls N]\n");
    return 2;
  }
  AppRig rig;
  if (hist_path) {
    std::string err;
    if (!rig.emu.loadHistogramFile(hist_path, &err)) {
      std::fprintf(stderr, "histogram file: %s\n", err.c_str());
      return 1;
    }
  }
  std::ifstream in(cmd_path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "cannot open %s\n", cmd_path);
    return 1;
  }
  std::vector<uint8_t> cmds((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  rig.boot();
  rig.app->feed(cmds.data(), static_cast<uint16_t>(cmds.size()));
  for (long i = 0; i < polls; ++i) rig.app->poll();
  std::fwrite(rig.out.bytes.data(), 1, rig.out.bytes.size(), stdout);
  std::fprintf(stderr, "fw_serial_dump: %zu serial bytes, %u measurements, sim time %.3f s\n", rig.out.bytes.size(),
               static_cast<unsigned>(rig.app->counters().measurements), static_cast<double>(rig.clock.nowUs()) / 1e6);
  return 0;
}
#endif  // PIO_UNIT_TESTING
