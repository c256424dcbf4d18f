# SPDX-License-Identifier: MIT
"""Helpers of the protocol tests: golden vectors, the C++ echo device path, pty pairs."""

from __future__ import annotations

import json
import os
import tty
from pathlib import Path

from tofprox import protocol as p

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "protocol" / "vectors" / "vectors.json"
ECHO_DEVICE = ROOT / "build" / "tests-firmware" / "bin" / "echo_device"


def load_vectors() -> dict:
    return json.loads(VECTORS.read_text(encoding="utf-8"))


class PtyPair:
    """A pseudo-terminal: `master` fd for the fake device, `path` of the raw slave for the host."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass  # already closed by the test (an "unplug")


def build(vector: dict):
    """The message a golden message vector describes (enum fields by name, arrays as tuples)."""
    cls = {c.NAME: c for c in p.MESSAGES}[vector["message"]]
    kwargs = {}
    for name, value in vector["fields"].items():
        kwargs[name] = tuple(value) if isinstance(value, list) else value
    for fname, enum_cls in cls._ENUMS:
        kwargs[fname] = enum_cls[kwargs[fname]]
    return cls(**kwargs, seq=vector["seq"])
