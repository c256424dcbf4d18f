# SPDX-License-Identifier: MIT
"""Integrity of the capture store's frames: the per-frame CRC-32, the checks a pose's frames
must pass before they are trusted, and the migrations of older layouts (1 → 2 adds the
checksums, 2 → 3 keys the frames by channel).

:class:`tofprox.store.CaptureStore` uses these; they hold no state of their own.
"""

from __future__ import annotations

import json
import sqlite3
import struct
import zlib
from dataclasses import dataclass

import numpy as np

from tofprox.interfaces import N_BINS

__all__ = ["MAX_COUNT", "StoreProblem", "frame_crc", "pose_problem", "migrate_1_to_2",
           "migrate_2_to_3", "frames_table", "rollback"]

#: The TMF8820's histogram bins are 24-bit counters: a larger stored value is damage.
MAX_COUNT = (1 << 24) - 1


@dataclass(frozen=True)
class StoreProblem:
    """A pose whose stored data cannot be trusted (``pose_index``) and why, in one sentence."""

    pose_index: int
    reason: str
    orphan: bool = False  # frames without their pose row (a write torn outside a transaction)

    def __str__(self) -> str:
        return f"pose {self.pose_index}: {self.reason}"


def rollback(db: sqlite3.Connection) -> None:
    """ROLLBACK if a transaction is open (SQLITE_FULL has already rolled it back itself)."""
    if db.in_transaction:
        db.execute("ROLLBACK")


_ROW = struct.Struct("<qqqqqqdq")


def frame_crc(pose_index: int, frame_index: int, channel: int, sequence: int, t_start_us: int,
               t_end_us: int, host_time_s: float, boot_counter: int, counts: bytes) -> int:
    """CRC-32 (zlib) of one frame row: its numbers packed little-endian, then the counts."""
    head = _ROW.pack(pose_index, frame_index, channel, sequence, t_start_us, t_end_us,
                     host_time_s, boot_counter)
    return zlib.crc32(counts, zlib.crc32(head))


def pose_problem(rows: list, n_expected: int, checksums: bool) -> str | None:
    """Why the frame rows of one pose cannot be trusted, or None.

    ``rows``: ``(pose_index, frame_index, channel, sequence, t_start_us, t_end_us, host_time_s,
    boot_counter, counts, crc32)`` in frame order; ``checksums``: the store has the crc32 column.
    """
    if len(rows) != n_expected:
        return f"holds {len(rows)} of its {n_expected} frames"
    for i, r in enumerate(rows):
        if r[1] != i:
            return f"frame indices are not 0..{n_expected - 1} (frame {r[1]} at {i})"
        if not isinstance(r[8], bytes) or len(r[8]) != 4 * N_BINS:
            return f"frame {i} has no 128-bin histogram"
        if checksums:
            try:
                ok = r[9] is not None and frame_crc(*r[:9]) == r[9]
            except (struct.error, TypeError):
                ok = False
            if not ok:
                return f"frame {i} fails its checksum (the stored data is damaged)"
        peak = int(np.frombuffer(r[8], dtype="<u4").max())
        if peak > MAX_COUNT:
            return (f"frame {i} holds a count of {peak}, more than the 24-bit sensor can "
                    f"produce ({MAX_COUNT}): the stored data is damaged")
    return None


def migrate_1_to_2(db: sqlite3.Connection, version: int) -> None:
    """Schema 1 → 2 in one transaction: add the crc32 column and fill it for the stored frames.

    Damage done before the migration cannot be seen by a checksum computed now; the count
    range and frame-count checks still apply to those frames.
    """
    db.execute("BEGIN IMMEDIATE")
    try:
        cols = {r[1] for r in db.execute("PRAGMA table_info(frames)")}
        if "crc32" not in cols:
            db.execute("ALTER TABLE frames ADD COLUMN crc32 INTEGER")
        rows = db.execute("SELECT pose_index, frame_index, channel, sequence, t_start_us, "
                          "t_end_us, host_time_s, boot_counter, counts FROM frames").fetchall()
        db.executemany("UPDATE frames SET crc32 = ? WHERE pose_index = ? AND frame_index = ?",
                       [(frame_crc(*r), r[0], r[1]) for r in rows])
        db.execute("INSERT OR REPLACE INTO meta(key, value) VALUES ('schema_version', ?)",
                   (json.dumps(version),))
        db.execute("INSERT OR REPLACE INTO meta(key, value) VALUES ('migrated_from', ?)",
                   (json.dumps(1),))
    except BaseException:
        rollback(db)
        raise
    db.execute("COMMIT")


def frames_table(name: str = "frames") -> str:
    """``CREATE TABLE`` of the frames table (schema 3: keyed by pose, channel, frame)."""
    return f"""CREATE TABLE IF NOT EXISTS {name} (
    pose_index INTEGER NOT NULL REFERENCES poses(pose_index),
    frame_index INTEGER NOT NULL,
    channel INTEGER NOT NULL,
    sequence INTEGER NOT NULL,
    t_start_us INTEGER NOT NULL,
    t_end_us INTEGER NOT NULL,
    host_time_s REAL NOT NULL,
    boot_counter INTEGER NOT NULL,
    counts BLOB NOT NULL,
    crc32 INTEGER,
    PRIMARY KEY (pose_index, channel, frame_index)
)"""


_COLUMNS = ("pose_index, frame_index, channel, sequence, t_start_us, t_end_us, host_time_s, "
            "boot_counter, counts, crc32")


def migrate_2_to_3(db: sqlite3.Connection, version: int, migrated_from: int) -> None:
    """Schema 2 → 3 in one transaction: the frames re-keyed by (pose, channel, frame).

    The rows, checksums included, are copied unchanged. A store of one channel gets
    ``meta["channels"] = [meta["channel"]]`` when it names its channel, so that channel's
    frames are read (and resumed) as before. ``migrated_from`` keeps the oldest layout.
    """
    db.execute("BEGIN IMMEDIATE")
    try:
        db.execute(frames_table("frames_v3"))
        db.execute(f"INSERT INTO frames_v3 ({_COLUMNS}) SELECT {_COLUMNS} FROM frames")
        db.execute("DROP TABLE frames")
        db.execute("ALTER TABLE frames_v3 RENAME TO frames")
        meta = {k: json.loads(v) for k, v in db.execute("SELECT key, value FROM meta")}
        updates = {"schema_version": version,
                   "migrated_from": meta.get("migrated_from", migrated_from)}
        if "channels" not in meta and isinstance(meta.get("channel"), int):
            updates["channels"] = [meta["channel"]]
        db.executemany("INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)",
                       [(k, json.dumps(v)) for k, v in updates.items()])
    except BaseException:
        rollback(db)
        raise
    db.execute("COMMIT")
