# SPDX-License-Identifier: MIT
"""Local offline stand-in for PlatformIO's atmelavr platform (Debian toolchain)."""

from platformio.public import PlatformBase


class AtmelavrPlatform(PlatformBase):
    """PlatformIO derives the class name from platform.json's name ("atmelavr")."""
