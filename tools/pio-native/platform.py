# SPDX-License-Identifier: MIT
"""Local offline stand-in for PlatformIO's native platform."""

from platformio.public import PlatformBase


class NativePlatform(PlatformBase):
    """Host builds with the system gcc/g++."""
