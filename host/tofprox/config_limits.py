# SPDX-License-Identifier: MIT
"""Check a :class:`~tofprox.interfaces.SensorConfig` against the protocol's CONFIGURE limits.

The limits live in ``protocol/spec.yaml`` only (rendered into ``tofprox.protocol.LIMITS``);
the firmware NACKs a value outside them, so every backend refuses the same values up front.
"""

from __future__ import annotations

import dataclasses

from tofprox.errors import ConfigError
from tofprox.interfaces import SensorConfig
from tofprox.protocol import LIMITS

__all__ = ["check_sensor_config"]


def check_sensor_config(config: SensorConfig) -> None:
    """Raise :class:`ConfigError` naming the first field outside its CONFIGURE limits."""
    for field in dataclasses.fields(SensorConfig):
        bounds = LIMITS.get(("CONFIGURE", field.name))
        if bounds is None:
            continue
        lo, hi = bounds
        value = getattr(config, field.name)
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise ConfigError(
                f"sensor config {field.name} = {value} is outside the protocol's limits "
                f"{lo if lo is not None else '-inf'}..{hi if hi is not None else 'inf'}",
                f"set {field.name} within those limits (protocol/spec.yaml, message CONFIGURE)")
    if config.first_bin > config.last_bin:
        raise ConfigError(f"sensor config bin range {config.first_bin}..{config.last_bin} is empty",
                          "use first_bin ≤ last_bin (the paper uses 1..80)")
