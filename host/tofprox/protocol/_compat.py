# SPDX-License-Identifier: MIT
"""The one place that decides whether the host may talk to a device (see protocol/README.md)."""

from __future__ import annotations

import logging

from ..errors import DeviceError
from ._generated import PROTOCOL_VERSION, SCHEMA_HASH, Hello

__all__ = ["check_compatible"]

_log = logging.getLogger(__name__)


def check_compatible(hello: Hello, *, allow_mismatch: bool = False) -> None:
    """Refuse a device whose schema hash differs from the host's.

    The rule (protocol/README.md, "Compatibility"): the host and the firmware must have been
    generated from the same spec content, i.e. report the same schema hash. Versions are
    named in the error so a human can tell which side to update; they do not relax the rule.

    Parameters
    ----------
    hello:
        The device's HELLO.
    allow_mismatch:
        Debugging only: log a warning instead of raising.

    Raises
    ------
    DeviceError
        The hashes differ (and ``allow_mismatch`` is false). The message names both hashes
        and both versions.
    """
    if hello.schema_hash == SCHEMA_HASH:
        return
    host_v = f"{PROTOCOL_VERSION[0]}.{PROTOCOL_VERSION[1]}"
    dev_v = f"{hello.protocol_major}.{hello.protocol_minor}"
    message = (
        f"device protocol is incompatible: device schema hash 0x{hello.schema_hash:08X} "
        f"(protocol {dev_v}, firmware {hello.firmware_version!r}) != host schema hash "
        f"0x{SCHEMA_HASH:08X} (protocol {host_v})"
    )
    if allow_mismatch:
        _log.warning("%s; continuing because allow_mismatch=True (debugging only)", message)
        return
    raise DeviceError(
        message,
        hint="flash firmware built from this checkout (pio run -t upload), or install the host "
        "version that matches the firmware; pass allow_mismatch=True only to debug",
    )
