# SPDX-License-Identifier: MIT
"""ZoneProcessor: the histograms of one measurement are fused once every watched zone is there;
a measurement missing a zone gives no record; another boot is refused."""

import numpy as np
import pytest

from tofprox.errors import ConfigError, DeviceError
from tofprox.interfaces import ChannelHistogram, JointState
from tofprox.live_zones import ZoneProcessor
from tofprox.method import Detection


class Stub:
    """A detector that reports an object at ``distances[seq]`` (None: nothing) and remembers
    the histogram it was given."""

    def __init__(self, distances):
        self.distances = distances
        self.seen = []

    def detect(self, hist, q, boot_counter=None):
        self.seen.append(np.asarray(hist).copy())
        d = self.distances[int(hist[1])]   # bin 1 carries the measurement's sequence
        return Detection(d, (), np.zeros(3), 15)


def hist(channel, seq, boot=2):
    counts = np.zeros(80, np.uint32)
    counts[0] = seq
    counts[1] = 100 + channel
    return ChannelHistogram(0, channel, seq, seq * 300_000, seq * 300_000 + 230_000,
                            seq * 0.3 + 0.3, 1, counts, boot)


def make(distances):
    stubs = {c: Stub(d) for c, d in distances.items()}
    proc = ZoneProcessor(stubs, expected_boot=2)
    for t in np.arange(0.0, 3.0, 0.008):
        proc.add_joint(JointState(float(t), np.zeros(6)))
    return proc, stubs


def test_closest_zone_wins_and_every_zone_is_reported():
    proc, stubs = make({1: [0.30, None], 4: [0.12, None], 7: [None, None]})
    out = [proc.process(hist(c, s)) for s in (0, 1) for c in (0, 1, 4, 7)]
    recs = [r for r in out if r is not None]
    assert len(recs) == 2 and out[3] is recs[0]            # a record when zone 7 completes seq 0
    assert recs[0]["distance_m"] == 0.12 and recs[0]["channel"] == 4
    assert recs[0]["zones"] == {"1": 0.3, "4": 0.12, "7": None}
    assert recs[1]["distance_m"] is None and recs[1]["channel"] is None
    for c, stub in stubs.items():                           # each zone got its own histogram
        assert [h[2] for h in stub.seen] == [100 + c, 100 + c]
    assert proc.last[2].distance_m is None and proc.channel == 1


def test_a_measurement_missing_a_zone_gives_no_record():
    proc, _ = make({2: [0.2] * 3, 3: [0.2] * 3})
    frames = [hist(2, 0), hist(2, 1), hist(3, 1), hist(2, 2), hist(3, 2)]
    recs = [r for f in frames if (r := proc.process(f)) is not None]
    assert [r["seq"] for r in recs] == [1, 2] and proc.incomplete == 1


def test_another_boot_and_bad_zones_are_refused():
    proc, _ = make({5: [None]})
    with pytest.raises(DeviceError, match="power-cycled"):
        proc.process(hist(5, 0, boot=3))
    with pytest.raises(ConfigError, match="zones 1..9"):
        ZoneProcessor({0: Stub([None])})
