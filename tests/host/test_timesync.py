# SPDX-License-Identifier: MIT
"""ClockSync (offset + drift from one-way pairs) and JointBuffer interpolation."""

import numpy as np
import pytest

from tofprox.interfaces import JointState
from tofprox.timesync import ClockSync, JointBuffer, lower_envelope_line


def test_lower_envelope_recovers_line_under_positive_jitter():
    rng = np.random.default_rng(1)
    x = np.sort(rng.uniform(0, 300, 800))
    y = 12.5 + 1.0003 * x + rng.exponential(0.01, x.size)
    a, b = lower_envelope_line(x, y)
    assert np.all(y - (a + b * x) >= -1e-9)
    assert b == pytest.approx(1.0003, abs=2e-6) and a == pytest.approx(12.5, abs=2e-3)


def test_clock_sync_offset_drift_and_reset_on_reboot():
    rng = np.random.default_rng(2)
    sync = ClockSync(min_span_s=10)
    for k in range(400):
        dev_us = 1_000_000 + k * 300_000
        true_host = 50.0 + (dev_us * 1e-6) * (1 + 200e-6)
        sync.add(dev_us, true_host + 0.002 + rng.exponential(0.004))
    assert sync.drift == pytest.approx(-200e-6, abs=5e-6)  # host runs 200 ppm faster
    t = 1_000_000 + 200 * 300_000
    assert sync.to_host(t) == pytest.approx(50.0 + t * 1e-6 * (1 + 200e-6) + 0.002, abs=1e-3)
    sync.add(5, 200.0)  # device clock went backwards: restart
    assert len(sync) == 1


def test_joint_buffer_interpolates_and_refuses_outside():
    buf = JointBuffer(max_gap_s=0.05)
    for k in range(100):
        t = k * 0.008
        buf.add(JointState(t, np.full(6, 2.0 * t)))
    buf.add(JointState(0.5, np.zeros(6)))  # older than the latest: ignored
    np.testing.assert_allclose(buf.at(0.3013), 2 * 0.3013)
    with pytest.raises(LookupError):
        buf.at(5.0)
    buf.add(JointState(2.0, np.zeros(6)))
    with pytest.raises(LookupError, match="missing"):
        buf.at(1.5)
