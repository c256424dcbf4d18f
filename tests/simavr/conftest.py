# SPDX-License-Identifier: MIT
"""Fixtures of the firmware-in-the-loop tests: the promicro_sim ELF in simavr (issue 8).

The tests skip with the reason when the ELF or the harness are not built, unless
TOFPROX_REQUIRE_SIMAVR=1 (set by tools/check.d/50-firmware-simavr, which builds them first):
then a missing piece fails. Each test has a wall-clock alarm, so a hang fails fast.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from simavr_support import REQUIRE, SimavrDevice, missing_reason  # noqa: E402

TEST_TIMEOUT_S = 90


@pytest.fixture(autouse=True)
def _wall_clock_limit():
    def expired(signum, frame):
        raise TimeoutError(f"simavr test exceeded {TEST_TIMEOUT_S} s (firmware or harness hang?)")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(TEST_TIMEOUT_S)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture
def simavr(tmp_path):
    """Factory: ``simavr(feed=None, eeprom=None, trace_frames=False)`` -> running SimavrDevice."""
    why = missing_reason()
    if why:
        if REQUIRE:
            pytest.fail(f"TOFPROX_REQUIRE_SIMAVR=1 but {why}")
        pytest.skip(why)
    devices = []

    def start(**kwargs) -> SimavrDevice:
        d = SimavrDevice(tmp_path, **kwargs)
        devices.append(d)
        return d

    yield start
    for d in devices:
        d.close()
