# SPDX-License-Identifier: MIT
"""CaptureStore: the crash-safe, resumable SQLite file a reference sweep writes.

One file holds one sweep: its metadata (grid, sensor id, boot counter, versions, frames per
pose, the channels recorded) and, per pose, the commanded and measured joint angles and every
histogram captured there: ``n_frames`` measurements × the recorded channels (``meta["channels"]``,
e.g. the nine zones 1..9; ``meta["channel"]`` is the detection channel a plain
``build-model`` uses).
Each pose is written in ONE transaction, so a kill -9, a USB unplug or a robot protective stop
loses at most the pose in progress; a pose is either fully present or absent. The database runs
in WAL mode with ``synchronous=FULL``, so a committed pose also survives an OS crash.

Layout (``schema_version`` 3)::

    meta(key TEXT PRIMARY KEY, value TEXT)            -- JSON values
    poses(pose_index INTEGER PRIMARY KEY, q_target TEXT, q_actual TEXT,
          boot_counter INTEGER, t_host REAL, n_frames INTEGER)
    frames(pose_index, frame_index, channel, sequence, t_start_us, t_end_us,
           host_time_s, boot_counter, counts BLOB,   -- 128 x uint32 little endian
           crc32,                                    -- zlib.crc32 of the row (store_integrity.frame_crc)
           PRIMARY KEY (pose_index, channel, frame_index))

``frame_index`` counts the measurements of a pose (0..n_frames-1); the histograms of one
measurement share it across channels.

Every frame carries a CRC-32 of its whole row, so a flipped bit anywhere in it (SQLite's own
``integrity_check`` sees only its page structure) is found when the store is read:
:meth:`CaptureStore.records` (used by ``build-model``) and :meth:`CaptureStore.verify` (used by
``sweep --resume``, which removes and re-captures damaged poses) refuse a pose whose frames
fail their checksum, hold a count the 24-bit sensor cannot produce (≥ 2**24), or are fewer than
the sweep takes, for every recorded channel. Older stores are still read: schema 1 (no
checksums) with the other checks, schema 1 and 2 (one channel per pose, keyed by pose and
frame) as single-channel stores. Opened for writing they are migrated to schema 3 (checksums
added, frames re-keyed by channel), so ``sweep --resume`` continues them.

Histograms are stored as full 128-bin uint32 vectors (zeros where the device did not transfer
a bin), which is what :meth:`CaptureStore.poses` yields.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from tofprox.errors import ConfigError
from tofprox.interfaces import N_BINS, ChannelHistogram
from tofprox.store_records import (PoseRecord, by_channel, check_channels, frame_counts128,
                                   resolve_channel)
from tofprox.store_integrity import (MAX_COUNT, StoreProblem, frame_crc, frames_table,
                                     migrate_1_to_2, migrate_2_to_3, pose_problem, rollback)

__all__ = ["CaptureStore", "PoseRecord", "StoreProblem", "STORE_SCHEMA_VERSION", "MAX_COUNT"]

#: Version of the on-disk layout; bumped on any incompatible change.
STORE_SCHEMA_VERSION = 3
#: Older layouts this version still reads (and migrates when opened for writing).
_READABLE_SCHEMAS = (1, 2, 3)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS poses (
    pose_index INTEGER PRIMARY KEY,
    q_target TEXT NOT NULL,
    q_actual TEXT NOT NULL,
    boot_counter INTEGER NOT NULL,
    t_host REAL NOT NULL,
    n_frames INTEGER NOT NULL
);
""" + frames_table() + ";\n"

_REQUIRED_META = ("grid", "sensor_id", "boot_counter", "firmware_version", "protocol_version",
                  "n_frames")


class CaptureStore:
    """A reference-sweep capture file (SQLite).

    Open an existing store with ``CaptureStore(path)``; create one with
    :meth:`CaptureStore.create`. Use as a context manager or call :meth:`close`.

    Parameters
    ----------
    path:
        The ``.sqlite`` file.
    readonly:
        Open read-only (``build-model``, evaluation).
    """

    def __init__(self, path: str | Path, readonly: bool = False) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise ConfigError(f"capture store {self.path} is a directory",
                              "give the .sqlite file written by 'tofprox sweep'")
        if not self.path.is_file():
            raise ConfigError(f"capture store {self.path} does not exist",
                              "run 'tofprox sweep' to create it, or check the path")
        self._readonly = readonly
        try:
            rows = self._connect(readonly)
        except sqlite3.OperationalError as exc:
            if not readonly:
                raise ConfigError(f"{self.path} cannot be opened for writing ({exc})",
                                  "check that its directory is writable and the disk not full"
                                  ) from exc
            # A WAL store on a read-only file system (or in a read-only directory) cannot get
            # its -shm file: read it as immutable instead (nothing can change it there).
            try:
                rows = self._connect(readonly, immutable=True)
            except sqlite3.DatabaseError as exc2:
                raise self._not_a_store(exc2) from exc2
        except sqlite3.DatabaseError as exc:
            raise self._not_a_store(exc) from exc
        try:
            self._meta: dict[str, Any] = {k: json.loads(v) for k, v in rows}
        except (TypeError, ValueError) as exc:
            self._db.close()
            raise self._not_a_store(exc) from exc
        version = self._meta.get("schema_version")
        if version not in _READABLE_SCHEMAS:
            self._db.close()
            raise ConfigError(
                f"{self.path} has store schema version {version!r}, this tofprox reads "
                f"versions {', '.join(map(str, _READABLE_SCHEMAS))}",
                "use the tofprox version that wrote it")
        self._checksums = version >= 2
        if version < STORE_SCHEMA_VERSION and not readonly:
            self._migrate(version)

    def _connect(self, readonly: bool, immutable: bool = False) -> list:
        mode = "ro" if readonly else "rw"
        uri = f"file:{self.path.resolve()}?mode={mode}" + ("&immutable=1" if immutable else "")
        self._db = sqlite3.connect(uri, uri=True, isolation_level=None)
        try:
            if not readonly:
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=FULL")
            return self._db.execute("SELECT key, value FROM meta").fetchall()
        except BaseException:
            self._db.close()
            raise

    def _not_a_store(self, exc: Exception) -> ConfigError:
        return ConfigError(f"{self.path} is not a tofprox capture store ({exc})",
                           "pass the .sqlite file written by 'tofprox sweep'")

    def _migrate(self, version: int) -> None:
        """Schema 1 → 2 → 3 (:func:`~tofprox.store_integrity.migrate_1_to_2`, then
        :func:`~tofprox.store_integrity.migrate_2_to_3`); ``migrated_from`` keeps the oldest."""
        if version < 2:
            migrate_1_to_2(self._db, 2)
        migrate_2_to_3(self._db, STORE_SCHEMA_VERSION, version)
        self._meta = {k: json.loads(v) for k, v in
                      self._db.execute("SELECT key, value FROM meta").fetchall()}
        self._checksums = True

    @classmethod
    def create(cls, path: str | Path, meta: dict[str, Any]) -> "CaptureStore":
        """Create a new, empty store with ``meta``; refuses to overwrite an existing file.

        ``meta`` must contain at least ``grid``, ``sensor_id``, ``boot_counter``,
        ``firmware_version``, ``protocol_version`` and ``n_frames``; every value must be JSON.
        """
        path = Path(path)
        missing = [k for k in _REQUIRED_META if k not in meta]
        if missing:
            raise ConfigError(f"capture store metadata lacks {missing}")
        if "channels" not in meta and isinstance(meta.get("channel"), int):
            meta = dict(meta, channels=[meta["channel"]])   # one channel, named as such
        if "channels" in meta:
            check_channels(meta["channels"], meta.get("channel"))
        if path.exists():
            raise ConfigError(f"{path} already exists",
                              "pass --resume to continue that sweep, or choose another output")
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".creating")
        tmp.unlink(missing_ok=True)
        db = sqlite3.connect(tmp, isolation_level=None)
        try:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)
            db.execute("BEGIN")
            items = dict(meta, schema_version=STORE_SCHEMA_VERSION)
            db.executemany("INSERT INTO meta(key, value) VALUES (?, ?)",
                           [(k, json.dumps(v)) for k, v in items.items()])
            db.execute("COMMIT")
            db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        finally:
            db.close()
        for suffix in ("-wal", "-shm"):
            Path(str(tmp) + suffix).unlink(missing_ok=True)
        tmp.rename(path)  # atomic: a crash never leaves a half-initialised store at `path`
        return cls(path)

    # -- reading -------------------------------------------------------------------------------
    @property
    def meta(self) -> dict[str, Any]:
        """The sweep metadata (a copy): grid, sensor_id, boot_counter, versions, n_frames, ..."""
        return json.loads(json.dumps(self._meta))

    @property
    def channels(self) -> tuple[int, ...]:
        """The channels recorded at every pose (0 = reference, 1..9 = zones), ascending.

        ``meta["channels"]``; a store without it (written before multi-channel sweeps) holds one
        channel: ``meta["channel"]``, else the one its frames carry (``()`` while empty).
        """
        if "channels" in self._meta:
            return tuple(sorted(int(c) for c in self._meta["channels"]))
        if "channel" in self._meta:
            return (int(self._meta["channel"]),)
        return tuple(r[0] for r in self._db.execute(
            "SELECT DISTINCT channel FROM frames ORDER BY channel LIMIT 2"))

    @property
    def detection_channel(self) -> int | None:
        """The sweep's detection channel (``meta["channel"]``, else its only channel)."""
        if "channel" in self._meta:
            return int(self._meta["channel"])
        chans = self.channels
        return chans[0] if chans else None

    def recorded_channel(self, channel: int | None = None) -> int | None:
        """``channel`` (default: the detection channel), refused when it was not recorded."""
        if channel is None:
            return self.detection_channel
        return resolve_channel(self.path, int(channel), self.channels)

    def __len__(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM poses").fetchone()[0]

    def completed(self) -> set[int]:
        """Indices of the poses already stored."""
        return {r[0] for r in self._db.execute("SELECT pose_index FROM poses")}

    def boot_counters(self) -> list[int]:
        """Distinct device boot counters seen across the stored poses, in order of first use."""
        rows = self._db.execute(
            "SELECT boot_counter, MIN(pose_index) FROM poses GROUP BY boot_counter "
            "ORDER BY MIN(t_host)").fetchall()
        return [r[0] for r in rows]

    @property
    def _per_channel(self) -> bool:
        """Frames are selected by channel (``meta["channels"]``); an older store: all its frames."""
        return "channels" in self._meta

    def _pose_frames(self, pose_index: int, n_expected: int,
                     channel: int | None = None) -> tuple[list, str | None]:
        """The frame rows of one pose (of ``channel``, default the detection channel) and the
        first reason they cannot be trusted (or None)."""
        channel = self.detection_channel if channel is None else channel
        where, args = "pose_index = ?", (pose_index,)
        if self._per_channel:
            where, args = "pose_index = ? AND channel = ?", (pose_index, channel)
        rows = self._db.execute(
            "SELECT pose_index, frame_index, channel, sequence, t_start_us, t_end_us, "
            f"host_time_s, boot_counter, counts, {'crc32' if self._checksums else 'NULL'} "
            f"FROM frames WHERE {where} ORDER BY frame_index", args).fetchall()
        reason = pose_problem(rows, n_expected, self._checksums)
        if reason is not None and self._per_channel and len(self.channels) > 1:
            reason = f"channel {channel}: {reason}"
        return rows, reason

    def _pose_problem(self, pose_index: int, n: int) -> str | None:
        """The first reason any recorded channel of a pose cannot be trusted (or None)."""
        if self._per_channel:
            extra = self._db.execute(
                "SELECT DISTINCT channel FROM frames WHERE pose_index = ? AND channel NOT IN "
                f"({','.join('?' * len(self.channels))})",
                (pose_index, *self.channels)).fetchall()
            if extra:
                return (f"holds frames of channel {extra[0][0]}, which the sweep does not "
                        "record")
        for channel in (self.channels if self._per_channel else (None,)):
            _, reason = self._pose_frames(pose_index, n, channel)
            if reason is not None:
                return reason
        return None

    def verify(self) -> list[StoreProblem]:
        """Every pose whose data cannot be trusted (any recorded channel), and frames stored
        without their pose."""
        n = int(self._meta["n_frames"])
        problems = []
        for (pose_index, n_pose) in self._db.execute(
                "SELECT pose_index, n_frames FROM poses ORDER BY pose_index").fetchall():
            reason = self._pose_problem(pose_index, n)
            if reason is None and n_pose != n:
                reason = f"records {n_pose} frames, the sweep takes {n}"
            if reason is not None:
                problems.append(StoreProblem(pose_index, reason))
        for (pose_index, count) in self._db.execute(
                "SELECT pose_index, COUNT(*) FROM frames WHERE pose_index NOT IN "
                "(SELECT pose_index FROM poses) GROUP BY pose_index ORDER BY pose_index"):
            problems.append(StoreProblem(pose_index, f"{count} frames are stored without the "
                                         "pose itself (an interrupted write)", orphan=True))
        return problems

    def intact(self) -> set[int]:
        """Indices of the poses stored whole and undamaged (:meth:`verify` finds nothing)."""
        return self.completed() - {p.pose_index for p in self.verify()}

    def repair(self) -> list[StoreProblem]:
        """Remove every pose :meth:`verify` finds (so a resumed sweep captures it again) and
        every orphan frame; returns what was removed."""
        if self._readonly:
            raise ConfigError(f"{self.path} was opened read-only")
        problems = self.verify()
        if not problems:
            return []
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            for p in problems:
                db.execute("DELETE FROM frames WHERE pose_index = ?", (p.pose_index,))
                db.execute("DELETE FROM poses WHERE pose_index = ?", (p.pose_index,))
        except BaseException:
            rollback(db)
            raise
        db.execute("COMMIT")
        return problems

    def records(self, channel: int | None = None) -> Iterator[PoseRecord]:
        """Every stored pose with its data of ``channel`` (default: the detection channel), in
        pose-index order (:meth:`record` each).
        """
        channel = self.recorded_channel(channel)
        for (pose_index,) in self._db.execute(
                "SELECT pose_index FROM poses ORDER BY pose_index").fetchall():
            yield self.record(pose_index, channel)

    def record(self, pose_index: int, channel: int | None = None) -> PoseRecord:
        """One stored pose with its data of ``channel`` (default: the detection channel).

        Raises :class:`ConfigError` when the pose is not stored, when ``channel`` was not
        recorded (naming those that were), or when the pose's frames of it are missing, fail
        their checksum, or hold counts ≥ 2**24 (see :meth:`verify`).
        """
        channel = self.recorded_channel(channel)
        row = self._db.execute("SELECT q_target, q_actual, boot_counter FROM poses WHERE "
                               "pose_index = ?", (pose_index,)).fetchone()
        if row is None:
            raise ConfigError(f"{self.path}: pose {pose_index} is not stored")
        q_target, q_actual, boot = row
        frame_rows, reason = self._pose_frames(pose_index, int(self._meta["n_frames"]), channel)
        if reason is not None:
            raise ConfigError(f"{self.path}: pose {pose_index} {reason}",
                              "run the same 'tofprox sweep ... --resume': it removes "
                              "damaged poses and captures them again")
        hists = np.frombuffer(b"".join(r[8] for r in frame_rows), dtype="<u4")
        return PoseRecord(
            pose_index=pose_index,
            q_target=self._joint_angles(pose_index, "q_target", q_target),
            q_actual=self._joint_angles(pose_index, "q_actual", q_actual),
            boot_counter=boot,
            hists=hists.reshape(len(frame_rows), N_BINS).astype(np.uint32),
            t_start_us=np.array([r[4] for r in frame_rows], dtype=np.int64),
            t_end_us=np.array([r[5] for r in frame_rows], dtype=np.int64),
            channel=channel,
        )

    def _joint_angles(self, pose_index: int, column: str, text: str) -> np.ndarray:
        """A pose row's stored joint angles (rad, shape (6,)); damage is named, not raised raw."""
        try:
            q = np.asarray(json.loads(text), dtype=np.float64)
            ok = q.shape == (6,) and bool(np.isfinite(q).all())
            why = "not 6 finite angles"
        except (TypeError, ValueError) as exc:
            ok, why = False, f"unreadable ({exc})"
        if not ok:
            raise ConfigError(f"{self.path}: pose {pose_index} has damaged {column}: {why}",
                              "run the same 'tofprox sweep ... --resume': it removes "
                              "damaged poses and captures them again")
        return q

    def poses(self, channel: int | None = None) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
        """``(pose_index, q, hists)`` per stored pose, in pose-index order.

        ``q`` is the commanded grid node, shape ``(6,)``, rad (the measured angles are in
        :meth:`records`); ``hists`` is ``(n_frames, 128)`` uint32 of ``channel`` (default: the
        detection channel).
        """
        for rec in self.records(channel):
            yield rec.pose_index, rec.q_target, rec.hists

    # -- writing -------------------------------------------------------------------------------
    def add_pose(self, pose_index: int, q_target: Sequence[float], q_actual: Sequence[float],
                 frames: Sequence[ChannelHistogram], t_host: float) -> None:
        """Store one pose and all its frames atomically.

        ``frames``: the pose's histograms in capture order, ``meta["n_frames"]`` of every
        recorded channel (:attr:`channels`); a store of one channel takes them as before.
        Raises :class:`ConfigError` if the pose is already stored (no duplicates) or if the
        frames per channel differ from ``meta["n_frames"]``.
        """
        if self._readonly:
            raise ConfigError(f"{self.path} was opened read-only")
        n = int(self._meta["n_frames"])
        groups = by_channel(pose_index, frames, n,
                            self.channels if self._per_channel else None)
        boots = {f.boot_counter for f in frames}
        if len(boots) != 1:
            raise ConfigError(f"pose {pose_index}: frames from several device boots {boots}",
                              "the device restarted during the pose; capture it again")
        rows = []
        for group in groups:
            for i, f in enumerate(group):
                row = (int(pose_index), i, int(f.channel), int(f.sequence), int(f.t_start_us),
                       int(f.t_end_us), float(f.host_time_s), int(f.boot_counter),
                       frame_counts128(f))
                rows.append(row + (frame_crc(*row),))
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            if db.execute("SELECT 1 FROM poses WHERE pose_index = ?", (pose_index,)).fetchone() \
                    is None:
                # Frames left without their pose (a torn write) are not that pose: replace them.
                db.execute("DELETE FROM frames WHERE pose_index = ?", (pose_index,))
            db.execute("INSERT INTO poses VALUES (?, ?, ?, ?, ?, ?)",
                       (pose_index, json.dumps([float(x) for x in q_target]),
                        json.dumps([float(x) for x in q_actual]), boots.pop(), t_host, n))
            db.executemany("INSERT INTO frames(pose_index, frame_index, channel, sequence, "
                           "t_start_us, t_end_us, host_time_s, boot_counter, counts, crc32) "
                           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
        except sqlite3.IntegrityError as exc:
            rollback(db)
            raise ConfigError(f"pose {pose_index} is already in {self.path}") from exc
        except BaseException:
            rollback(db)
            raise
        db.execute("COMMIT")

    def set_meta(self, key: str, value: Any) -> None:
        """Add or replace one metadata entry (JSON value)."""
        self._db.execute("INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)",
                         (key, json.dumps(value)))
        self._meta[key] = json.loads(json.dumps(value))

    def close(self) -> None:
        """Close the database."""
        self._db.close()

    def __enter__(self) -> "CaptureStore":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
