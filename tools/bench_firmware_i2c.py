#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Build and run the firmware frame-budget benchmark (tests/firmware/test_app/fw_bench_i2c.cpp).

Prints I2C bytes and bus time per measurement at 400 kHz and 1 MHz, USB bytes per measurement and
the legacy CSV baseline, for a few trims. Not a timed test: the figures come from the emulated
bus (9 bits per byte + START/STOP), so they are deterministic.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

__all__ = ["main"]

ROOT = Path(__file__).resolve().parent.parent
PROGRAM = ROOT / "build" / "tests-firmware" / "bin" / "fw_bench_i2c"


def main() -> int:
    build = subprocess.run(["make", "-C", str(ROOT / "tests" / "firmware"), "-j4", str(PROGRAM)],
                           capture_output=True, text=True)
    if build.returncode != 0:
        print(build.stdout[-2000:], build.stderr[-2000:], file=sys.stderr)
        print("error: building the benchmark failed (needs g++ and make: bash tools/setup.sh --system)",
              file=sys.stderr)
        return 1
    return subprocess.run([str(PROGRAM)]).returncode


if __name__ == "__main__":
    raise SystemExit(main())
