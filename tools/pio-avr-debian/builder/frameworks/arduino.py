# SPDX-License-Identifier: MIT
"""Arduino AVR core from Debian's arduino-core-avr (/usr/share/arduino/hardware/arduino/avr)."""

import os
from os.path import isdir, join

from SCons.Script import DefaultEnvironment

env = DefaultEnvironment()
board = env.BoardConfig()

CORE_ROOT = os.environ.get("TOFPROX_ARDUINO_AVR", "/usr/share/arduino/hardware/arduino/avr")
if not isdir(join(CORE_ROOT, "cores", "arduino")):
    raise SystemExit(
        f"Arduino AVR core not found in {CORE_ROOT}: install Debian's arduino-core-avr "
        "(bash tools/setup.sh --system) or set TOFPROX_ARDUINO_AVR")

core_dir = join(CORE_ROOT, "cores", board.get("build.core", "arduino"))
variant_dir = join(CORE_ROOT, "variants", board.get("build.variant"))

env.Append(
    CPPDEFINES=[
        ("ARDUINO", 10819),
        "ARDUINO_ARCH_AVR",
        ("ARDUINO_%s" % board.get("build.board", "AVR_BOARD"), None),
        # Debian 12's core uses DECIMAL_DIG, which gcc-avr 5.4 defines only for C (toolchain.md §4)
        ("DECIMAL_DIG", "__DECIMAL_DIG__"),
        ("USB_PRODUCT", '\\"%s\\"' % board.get("build.usb_product", "Arduino")),
        ("USB_MANUFACTURER", '\\"%s\\"' % board.get("build.usb_manufacturer", "Unknown")),
    ],
    CCFLAGS=board.get("build.extra_flags", "").split(),
    CPPPATH=[core_dir, variant_dir],
    LIBSOURCE_DIRS=[join(CORE_ROOT, "libraries")],
)

# The core as a static library (linking it as loose objects costs ~1.4 KB flash, toolchain.md §5).
env.Prepend(LIBS=[env.BuildLibrary(join("$BUILD_DIR", "FrameworkArduino"), core_dir)])
