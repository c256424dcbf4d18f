# SPDX-License-Identifier: MIT
"""Identity constants of the simulated device (the one place they are defined)."""

from __future__ import annotations

__all__ = ["SIM_FIRMWARE_VERSION", "SIM_SENSOR_APP_VERSION", "SIM_BOARD", "protocol_identity"]

SIM_FIRMWARE_VERSION = "sim-0.1.0"
SIM_SENSOR_APP_VERSION = "sim-tmf8820"
SIM_BOARD = "sim"


def protocol_identity() -> tuple[str, int]:
    """``(protocol_version "major.minor", schema_hash)`` taken from :mod:`tofprox.protocol`."""
    from tofprox.protocol import PROTOCOL_VERSION, SCHEMA_HASH

    major, minor = PROTOCOL_VERSION
    return f"{major}.{minor}", int(SCHEMA_HASH)
