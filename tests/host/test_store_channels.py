# SPDX-License-Identifier: MIT
"""Capture stores of several channels per pose, and stores of older tofprox versions (schema 2,
one channel, frames keyed by pose and frame) read, migrated and resumed."""

import sqlite3

import numpy as np
import pytest

from tofprox.errors import ConfigError, DeviceError
from tofprox.interfaces import ChannelHistogram
from tofprox.method import ReferenceModel
from tofprox.store import CaptureStore
from tofprox.sweep import SweepSettings, capture_frames
from tofprox.timesync import ClockSync

GRID = {"joints": [3], "start": [0.0], "step": [0.1], "count": [2], "base_q": [0.0] * 6}
META = {"grid": GRID, "sensor_id": 1, "boot_counter": 3, "firmware_version": "2.0.0",
        "protocol_version": "2.0", "n_frames": 3, "channel": 5}


def hist(channel, seq, pose=0, boot=3):
    """A histogram whose counts say which channel, measurement and pose it is (the truth)."""
    counts = np.full(80, 1000 * channel + 10 * seq + pose, dtype=np.uint32)
    counts[seq % 80] += 7  # frames of a pose differ (a variance per bin)
    return ChannelHistogram(0, channel, seq, seq * 300_000, seq * 300_000 + 230_000,
                            seq * 0.3 + 0.3, 1, counts, boot)


def measurements(channels, n, pose=0):
    return [hist(c, s, pose) for s in range(n) for c in channels]


def q(pose):
    """The grid node of ``pose`` (q4 = 0.1 rad per pose), rad."""
    out = np.zeros(6)
    out[3] = 0.1 * pose
    return out


def test_a_pose_of_nine_channels_round_trips_per_channel(tmp_path):
    chans = list(range(1, 10))
    with CaptureStore.create(tmp_path / "s.sqlite", dict(META, channels=chans)) as st:
        for pose in (0, 1):
            st.add_pose(pose, q(pose), q(pose), measurements(chans, 3, pose), 0.0)
    with CaptureStore(tmp_path / "s.sqlite", readonly=True) as st:
        assert st.channels == tuple(chans) and st.detection_channel == 5
        assert st.verify() == []
        for c in (1, 5, 9):
            recs = list(st.records(c))
            assert [r.pose_index for r in recs] == [0, 1]
            for r in recs:
                assert r.channel == c and r.hists.shape == (3, 128)
                np.testing.assert_array_equal(r.hists[:, 40],   # bin 40: counts[39]
                                              1000 * c + 10 * np.arange(3) + r.pose_index)
        default = [h for _, _, h in st.poses()]          # the detection channel, as before
        np.testing.assert_array_equal(default[0], next(st.records(5)).hists)
        with pytest.raises(ConfigError, match="did not record channel 0: its sweep recorded "
                                              "channels 1, 2, 3, 4, 5, 6, 7, 8, 9"):
            next(st.records(0))
        with pytest.raises(ConfigError, match="did not record channel 0"):
            ReferenceModel.from_store(st, channel=0, progress=False)


def test_add_pose_refuses_a_pose_missing_a_channel_or_a_frame(tmp_path):
    st = CaptureStore.create(tmp_path / "s.sqlite", dict(META, channels=[4, 5, 6]))
    with pytest.raises(ConfigError,
                       match=r"channels \[4, 5\], the sweep records channels \[4, 5, 6\]"):
        st.add_pose(0, np.zeros(6), np.zeros(6), measurements([4, 5], 3), 0.0)
    with pytest.raises(ConfigError, match="2 frames of channel 6, the sweep takes 3"):
        st.add_pose(0, np.zeros(6), np.zeros(6), measurements([4, 5, 6], 3)[:-1], 0.0)
    assert len(st) == 0
    with pytest.raises(ConfigError, match="detection channel 5 is not among"):
        CaptureStore.create(tmp_path / "t.sqlite", dict(META, channels=[1, 2]))


def test_damage_in_any_channel_names_the_pose_and_channel(tmp_path):
    path = tmp_path / "s.sqlite"
    with CaptureStore.create(path, dict(META, channels=[5, 7])) as st:
        st.add_pose(0, np.zeros(6), np.zeros(6), measurements([5, 7], 3), 0.0)
        st.add_pose(1, np.zeros(6), np.zeros(6), measurements([5, 7], 3, 1), 0.0)
    db = sqlite3.connect(path)
    db.execute("UPDATE frames SET sequence = 99 WHERE pose_index = 1 AND channel = 7 "
               "AND frame_index = 2")
    db.commit()
    db.close()
    with CaptureStore(path) as st:
        (problem,) = st.verify()
        assert problem.pose_index == 1 and "channel 7: frame 2 fails its checksum" in problem.reason
        assert len(list(st.records(5))) == 2          # channel 5 of pose 1 is intact
        assert [p.pose_index for p in st.repair()] == [1] and st.completed() == {0}


OLD_SCHEMA_2 = """
CREATE TABLE frames (
    pose_index INTEGER NOT NULL REFERENCES poses(pose_index), frame_index INTEGER NOT NULL,
    channel INTEGER NOT NULL, sequence INTEGER NOT NULL, t_start_us INTEGER NOT NULL,
    t_end_us INTEGER NOT NULL, host_time_s REAL NOT NULL, boot_counter INTEGER NOT NULL,
    counts BLOB NOT NULL, crc32 INTEGER, PRIMARY KEY (pose_index, frame_index));
"""


def _as_schema_2(path):
    """Rewrite a one-channel store in the layout tofprox wrote before nine-zone sweeps."""
    db = sqlite3.connect(path)
    rows = db.execute("SELECT * FROM frames").fetchall()
    db.execute("DROP TABLE frames")
    db.executescript(OLD_SCHEMA_2)
    db.executemany("INSERT INTO frames VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
    db.execute("UPDATE meta SET value = '2' WHERE key = 'schema_version'")
    db.execute("DELETE FROM meta WHERE key = 'channels'")
    db.commit()
    db.close()


def test_a_schema_2_single_channel_store_reads_and_migrates(tmp_path):
    path = tmp_path / "old.sqlite"
    with CaptureStore.create(path, META) as st:            # one channel, no "channels" key
        st.add_pose(0, np.zeros(6), np.zeros(6), measurements([5], 3), 0.0)
        st.add_pose(1, q(1), q(1), measurements([5], 3, 1), 0.0)
    _as_schema_2(path)
    with CaptureStore(path, readonly=True) as st:          # read as it is: not migrated
        assert st.meta["schema_version"] == 2 and st.channels == (5,)
        before = [h.copy() for _, _, h in st.poses()]
        assert st.verify() == [] and len(before) == 2
        with pytest.raises(ConfigError,
                           match="did not record channel 3: its sweep recorded channel 5\n"):
            next(st.records(3))
        model = ReferenceModel.from_store(st, progress=False)
        assert model.metadata["channel"] == 5
    with CaptureStore(path) as st:                         # opened for writing: migrated
        assert st.meta["schema_version"] == 3 and st.meta["migrated_from"] == 2
        assert st.meta["channels"] == [5] and st.verify() == []
        for h, (_, _, h2) in zip(before, st.poses()):
            np.testing.assert_array_equal(h, h2)           # nothing recorded was lost
        st.add_pose(5, np.zeros(6), np.zeros(6), measurements([5], 3, 5), 0.0)  # resumable
    db = sqlite3.connect(path)
    pk = [name for _, name in sorted((r[5], r[1]) for r in
                                     db.execute("PRAGMA table_info(frames)") if r[5])]
    assert pk == ["pose_index", "channel", "frame_index"]   # keyed by channel now
    db.close()


def test_capture_frames_groups_measurements_and_skips_incomplete_ones():
    stream = measurements([1, 2, 3], 6)
    del stream[4]                                          # measurement 1 lost channel 2
    got = capture_frames(iter(stream), 3, (1, 2, 3), not_before=0.0, sync=ClockSync(),
                         boot_counter=3)
    assert [(f.sequence, f.channel) for f in got] == [(s, c) for s in (0, 2, 3) for c in (1, 2, 3)]
    never = measurements([1, 2], 40)                       # channel 3 never arrives
    with pytest.raises(DeviceError, match="without channel 3"):
        capture_frames(iter(never), 3, (1, 2, 3), 0.0, ClockSync(), 3)


def test_sweep_settings_channels():
    assert SweepSettings().recorded == (5,)                # the library default: one channel
    assert SweepSettings(channels=(9, 1, 5)).recorded == (1, 5, 9)
    with pytest.raises(ConfigError, match="detection channel 5 is not among"):
        SweepSettings(channels=(1, 2))
    with pytest.raises(ConfigError, match="distinct channels 0..9"):
        SweepSettings(channels=(5, 5))
