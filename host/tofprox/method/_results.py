# SPDX-License-Identifier: MIT
"""What the detector returns: :class:`Segment`, :class:`Detection` (one frame) and
:class:`DetectionBatch` (N frames, with its flat :class:`SegmentTable`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

__all__ = ["Segment", "SegmentTable", "Detection", "DetectionBatch"]


class Segment(NamedTuple):
    """One detected object: a run of flagged bins (inclusive absolute bins) and its peak."""

    first_bin: int
    last_bin: int
    peak_bin: int          # integer argmax of h in the segment (absolute bin)
    distance_m: float      # from peak_position through the bin->distance map
    peak_position: float   # sub-bin peak (== peak_bin when subbin_peak="none")


@dataclass(frozen=True)
class Detection:
    """The result for one frame.

    Attributes
    ----------
    distance_m : distance to the closest detected object in m, or None.
    segments : all detections, nearest first.
    p : (b,) per-bin likelihood over the detection bins (NaN if out of range).
    first_bin : absolute bin of ``p[0]``.
    out_of_range : q lay outside the model's sampled range; no result.
    """

    distance_m: float | None
    segments: tuple[Segment, ...]
    p: np.ndarray
    first_bin: int
    out_of_range: bool = False

    @property
    def detected(self) -> bool:
        return self.distance_m is not None


_object_new = object.__new__

#: ``(distance_m, segments)`` of a frame without detections.
_NO_SEGMENTS = (None, ())


def _new_detection(distance_m, segments, p, first_bin, out_of_range) -> Detection:
    """``Detection(...)`` without the frozen ``__init__`` (one ``object.__setattr__`` per field):
    the same instance, built by filling its ``__dict__`` at once (single-frame path)."""
    d = _object_new(Detection)
    d.__dict__.update(distance_m=distance_m, segments=segments, p=p, first_bin=first_bin,
                      out_of_range=out_of_range)
    return d


#: ``Segment(...)`` without the NamedTuple ``__new__`` wrapper: ``_new_tuple(Segment, fields)``.
_new_tuple = tuple.__new__


class SegmentTable(NamedTuple):
    """All segments of a batch as flat (K,) arrays, grouped by row, nearest first within a row.

    ``row`` is the frame index; bins are absolute (inclusive); ``distance_m`` in m;
    ``peak_position`` the sub-bin peak (== ``peak_bin`` when subbin_peak="none").
    """

    row: np.ndarray            # (K,) intp
    first_bin: np.ndarray      # (K,) intp
    last_bin: np.ndarray       # (K,) intp
    peak_bin: np.ndarray       # (K,) intp
    distance_m: np.ndarray     # (K,) float64
    peak_position: np.ndarray  # (K,) float64

    def per_frame(self, n: int) -> list[tuple[Segment, ...]]:
        """The n-frame list of :class:`Segment` tuples (empty tuple where a frame has none)."""
        out: list = [()] * n
        cols = [a.tolist() for a in self[1:]]
        segs = [Segment(*fields) for fields in zip(*cols)]
        rows = self.row.tolist()
        k = 0
        while k < len(rows):
            r, k0 = rows[k], k
            while k < len(rows) and rows[k] == r:
                k += 1
            out[r] = tuple(segs[k0:k])
        return out


@dataclass(frozen=True)
class DetectionBatch:
    """Results for N frames as arrays (index it for a :class:`Detection`).

    Attributes
    ----------
    distance_m : (N,) closest distance in m, NaN where nothing was detected or out of range.
    out_of_range : (N,) bool.
    p : (N, b) per-bin likelihoods (NaN rows where out of range).
    segment_table : every segment of the batch as flat arrays (:class:`SegmentTable`).
    first_bin : absolute bin of ``p[:, 0]``.
    segments : N tuples of :class:`Segment`, nearest first (built from ``segment_table`` on
        first use, so callers that need only ``distance_m``/``p`` do not pay for N tuples).
    """

    distance_m: np.ndarray
    out_of_range: np.ndarray
    p: np.ndarray
    segment_table: SegmentTable
    first_bin: int

    def __len__(self) -> int:
        return len(self.distance_m)

    @cached_property
    def segments(self) -> list[tuple[Segment, ...]]:
        return self.segment_table.per_frame(len(self))

    def __getitem__(self, i: int) -> Detection:
        d = self.distance_m[i]
        return Detection(None if np.isnan(d) else float(d), self.segments[i], self.p[i],
                         self.first_bin, bool(self.out_of_range[i]))

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @property
    def detected(self) -> np.ndarray:
        return ~np.isnan(self.distance_m)
