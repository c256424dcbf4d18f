# SPDX-License-Identifier: MIT
"""Fixtures of the protocol tests."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from protocol_support import ECHO_DEVICE, ROOT, PtyPair


@pytest.fixture(scope="session")
def echo_device() -> Path:
    """Build (if stale) and return the C++ echo program; a build failure fails the test."""
    proc = subprocess.run(["make", "-s", "-C", str(ROOT / "tests" / "firmware"), str(ECHO_DEVICE)],
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        pytest.fail(f"building {ECHO_DEVICE.name} failed:\n{proc.stdout}\n{proc.stderr}")
    return ECHO_DEVICE


@pytest.fixture
def pty_pair():
    pair = PtyPair()
    yield pair
    pair.close()
