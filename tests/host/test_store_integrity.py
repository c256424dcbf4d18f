# SPDX-License-Identifier: MIT
"""Damaged capture data is refused with the pose named, and repaired by ``sweep --resume``;
models, calibrations and stores survive a full disk (the old file is kept whole)."""

from __future__ import annotations

import errno
import shutil
import sqlite3

import numpy as np
import pytest

from tofprox.cli import main
from tofprox.errors import ConfigError
from tofprox.method import Calibration, ReferenceModel
from tofprox.store import MAX_COUNT, CaptureStore

from host_support import tiny_config

@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    d = tmp_path_factory.mktemp("store")
    cfg = d / "sweep.toml"
    cfg.write_text(tiny_config(n_frames=4))
    store = d / "ref.sqlite"
    assert main(["sweep", "--config", str(cfg), "--out", str(store), "--no-progress"]) == 0
    return cfg, store


@pytest.fixture
def store(pristine, tmp_path):
    cfg, src = pristine
    dst = tmp_path / "ref.sqlite"
    shutil.copy(src, dst)
    return cfg, dst


def _sql(path, *statements):
    db = sqlite3.connect(path)
    for st in statements:
        db.execute(*st) if isinstance(st, tuple) else db.execute(st)
    db.commit()
    db.close()


def _flip_count(path, pose, frame, value):
    db = sqlite3.connect(path)
    blob = bytearray(db.execute("SELECT counts FROM frames WHERE pose_index=? AND frame_index=?",
                                (pose, frame)).fetchone()[0])
    blob[40:44] = int(value).to_bytes(4, "little")
    db.execute("UPDATE frames SET counts=? WHERE pose_index=? AND frame_index=?",
               (bytes(blob), pose, frame))
    db.commit()
    db.close()


def _build(store, tmp_path, capsys):
    rc = main(["build-model", str(store), "--out", str(tmp_path / "m.npz")])
    return rc, capsys.readouterr().err


def test_a_flipped_bit_in_a_count_is_refused_with_the_pose_named(store, tmp_path, capsys):
    cfg, path = store
    _flip_count(path, 5, 2, 268_435_977)  # the value the issue found accepted
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"  # SQLite sees nothing
    db.close()
    rc, err = _build(path, tmp_path, capsys)
    assert rc == 1 and "pose 5" in err and "checksum" in err
    assert not (tmp_path / "m.npz").exists()


def test_a_small_flip_in_a_timestamp_fails_the_checksum(store, tmp_path, capsys):
    cfg, path = store
    _sql(path, "UPDATE frames SET t_start_us = t_start_us + 1 WHERE pose_index=3 AND frame_index=0")
    rc, err = _build(path, tmp_path, capsys)
    assert rc == 1 and "pose 3 frame 0 fails its checksum" in err


def test_a_pose_missing_frames_is_refused_and_resume_recaptures_it(store, tmp_path, capsys):
    cfg, path = store
    _sql(path, "DELETE FROM frames WHERE pose_index=6 AND frame_index >= 1")
    rc, err = _build(path, tmp_path, capsys)
    assert rc == 1 and "pose 6 holds 1 of its 4 frames" in err
    assert main(["sweep", "--config", str(cfg), "--out", str(path), "--resume",
                 "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "removed pose 6: holds 1 of its 4 frames" in err and "8 of 8" in err
    with CaptureStore(path, readonly=True) as st:
        assert st.verify() == [] and st.intact() == set(range(8))
    assert _build(path, tmp_path, capsys)[0] == 0


def test_orphan_frames_are_explained_and_repaired_by_resume(store, tmp_path, capsys):
    cfg, path = store
    _sql(path, "DELETE FROM poses WHERE pose_index=5")
    with CaptureStore(path, readonly=True) as st:
        problems = st.verify()
    assert [(p.pose_index, p.orphan) for p in problems] == [(5, True)]
    assert "without the pose" in problems[0].reason
    assert main(["sweep", "--config", str(cfg), "--out", str(path), "--resume",
                 "--no-progress"]) == 0
    assert "8 of 8" in capsys.readouterr().err
    with CaptureStore(path, readonly=True) as st:
        assert st.verify() == []


def test_resume_does_not_report_a_damaged_store_complete(store, tmp_path, capsys):
    cfg, path = store
    _flip_count(path, 0, 0, 12345)
    assert main(["sweep", "--config", str(cfg), "--out", str(path), "--resume",
                 "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "1 " in out or "pose" in out  # the plan lists the pose to capture again
    with CaptureStore(path, readonly=True) as st:
        assert st.intact() == set(range(1, 8))


def test_a_schema_1_store_is_still_checked_and_migrated(store, tmp_path, capsys):
    cfg, path = store
    # Make it what an older tofprox wrote: no checksum column, schema_version 1.
    _sql(path, "ALTER TABLE frames DROP COLUMN crc32",
         "UPDATE meta SET value='1' WHERE key='schema_version'")
    _flip_count(path, 2, 1, MAX_COUNT + 1)
    rc, err = _build(path, tmp_path, capsys)
    assert rc == 1 and "pose 2 frame 1 holds a count of 16777216" in err
    _flip_count(path, 2, 1, 7)
    assert _build(path, tmp_path, capsys)[0] == 0  # readable without checksums
    with CaptureStore(path) as st:  # read-write: migrated
        assert st.meta["schema_version"] == 3 and st.meta["migrated_from"] == 1
        assert st.verify() == []
    _sql(path, "UPDATE frames SET sequence = sequence + 1 WHERE pose_index=4 AND frame_index=0")
    rc, err = _build(path, tmp_path, capsys)
    assert rc == 1 and "pose 4 frame 0 fails its checksum" in err


def test_a_future_schema_is_named(store):
    _, path = store
    _sql(path, "UPDATE meta SET value='9' WHERE key='schema_version'")
    with pytest.raises(ConfigError, match="schema version 9, this tofprox reads versions 1, 2, 3"):
        CaptureStore(path, readonly=True)


def test_a_valid_store_on_a_read_only_file_system_is_read(store, monkeypatch):
    """The WAL -shm file cannot be made there: SQLite refuses mode=ro, so read it immutable."""
    _, path = store
    real = sqlite3.connect

    def ro_fs(database, *a, **k):
        if isinstance(database, str) and "mode=ro" in database and "immutable=1" not in database:
            raise sqlite3.OperationalError("attempt to write a readonly database")
        return real(database, *a, **k)

    monkeypatch.setattr(sqlite3, "connect", ro_fs)
    with CaptureStore(path, readonly=True) as st:
        assert st.intact() == set(range(8))


def _full_disk_after(monkeypatch, n_bytes):
    """Make every file write fail with ENOSPC once ``n_bytes`` were written (like a full disk)."""
    import tofprox.atomic as atomic

    real_fdopen = atomic.os.fdopen

    class Full:
        def __init__(self, f):
            self.f, self.n = f, 0

        def write(self, b):
            if self.n + len(b) > n_bytes:
                self.f.write(b[: max(0, n_bytes - self.n)])
                raise OSError(errno.ENOSPC, "No space left on device")
            self.n += len(b)
            return self.f.write(b)

        def __getattr__(self, name):
            return getattr(self.f, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

    monkeypatch.setattr(atomic.os, "fdopen", lambda fd, mode: Full(real_fdopen(fd, mode)))


def test_build_model_on_a_full_disk_keeps_the_old_model(store, tmp_path, capsys, monkeypatch):
    _, path = store
    out = tmp_path / "m.npz"
    assert main(["build-model", str(path), "--out", str(out)]) == 0
    good = out.read_bytes()
    _full_disk_after(monkeypatch, 1000)
    rc = main(["build-model", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and "disk is full" in err and "Traceback" not in err
    assert out.read_bytes() == good
    ReferenceModel.load(out)  # still whole
    assert sorted(p.name for p in tmp_path.iterdir() if ".sqlite" not in p.name) == ["m.npz"]


def test_calibration_save_on_a_full_disk_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "boot-1.npz"
    Calibration(np.arange(128.0), 1, 50, {}).save(path)
    good = path.read_bytes()
    _full_disk_after(monkeypatch, 200)
    with pytest.raises(OSError) as exc:
        Calibration(np.zeros(128), 2, 50, {}).save(path)
    assert exc.value.errno == errno.ENOSPC
    assert path.read_bytes() == good and Calibration.load(path).boot_counter == 1
    assert [p.name for p in tmp_path.iterdir()] == ["boot-1.npz"]


def test_store_disk_full_mid_pose_keeps_every_stored_pose(store, capsys):
    """A pose is one transaction: SQLITE_FULL while writing it leaves the others whole."""
    from tofprox.cli_errors import describe
    from tofprox.interfaces import ChannelHistogram

    _, path = store
    with CaptureStore(path) as st:
        rec = next(st.records())
        pages = st._db.execute("PRAGMA page_count").fetchone()[0]
        st._db.execute(f"PRAGMA max_page_count = {pages}")  # the disk is full now
        frames = [ChannelHistogram(sensor=0, channel=5, sequence=i, t_start_us=i, t_end_us=i + 1,
                        host_time_s=float(i), first_bin=0, counts=np.full(128, 5, np.uint32),
                        boot_counter=rec.boot_counter) for i in range(4)]
        with pytest.raises(sqlite3.DatabaseError, match="full") as exc:
            for k in range(100, 400):
                st.add_pose(k, rec.q_target, rec.q_actual, frames, 0.0)
        assert "disk is full" in describe(exc.value) and "kept" in describe(exc.value)
        assert st.verify() == []
        assert set(range(8)) <= st.intact()
