# SPDX-License-Identifier: MIT
"""Live detection over several zones: one detector per zone, fused into the closest object.

``live`` / ``replay --zones`` feed every histogram to a :class:`ZoneProcessor`. The histograms
of one measurement (one ``sequence``) are collected until every watched zone has arrived; the
measurement is then aligned once (its lowest channel's timestamps, as :class:`LiveProcessor`
does for one zone), each zone's detector runs at that joint state, and
:class:`tofprox.method.ZoneFusion` reports the closest detection and its zone. A measurement
missing a zone (a histogram lost on the link) gives no record and is counted in
:attr:`ZoneProcessor.incomplete`.

The record is :func:`tofprox.live.detection_record`'s, with ``distance_m`` and ``segments`` of
the closest zone, plus ``"channel"`` (that zone's channel 1..9, null: nothing detected) and
``"zones"`` ({channel: distance_m or null} for every watched zone).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tofprox.errors import ConfigError
from tofprox.interfaces import N_BINS, ChannelHistogram, JointState
from tofprox.live import LiveProcessor, check_boot_counter, detection_record
from tofprox.method import ZoneFusion
from tofprox.timesync import ClockSync, JointBuffer

__all__ = ["ZoneProcessor"]


class ZoneProcessor:
    """Measurements of several zones → one fused record each.

    Parameters
    ----------
    detectors:
        {channel (1..9): detector} - one per watched zone, each with its own model and
        calibration (``detect(hist (128,), q (6,))``).
    expected_boot, sync, joints:
        As for :class:`tofprox.live.LiveProcessor`.
    """

    def __init__(self, detectors: dict[int, Any], expected_boot: int | None = None,
                 sync: ClockSync | None = None, joints: JointBuffer | None = None) -> None:
        bad = [c for c in detectors if not 1 <= int(c) <= 9]
        if bad or not detectors:
            raise ConfigError(f"zone detection needs zones 1..9, got {sorted(detectors)}",
                              "pass --zones all, or a list of zones 1..9")
        self.detectors = {int(c): d for c, d in sorted(detectors.items())}
        self.channels = tuple(self.detectors)
        self.fusion = ZoneFusion({c - 1: d for c, d in self.detectors.items()})
        self._one = LiveProcessor(None, self.channels[0], expected_boot, sync, joints)
        self._group: dict[int, ChannelHistogram] = {}
        self.incomplete = 0
        #: (hist, q, detection) of the zone shown (the closest detection, else the first zone).
        self.last: tuple | None = None
        self.channel = self.channels[0]

    @property
    def sync(self) -> ClockSync:
        return self._one.sync

    @property
    def joints(self) -> JointBuffer:
        return self._one.joints

    @property
    def dropped_timestamps(self) -> int:
        return self._one.dropped_timestamps

    @property
    def detector(self):
        """The detector of the zone in :attr:`last` (for the plot and Foxglove views)."""
        return self.detectors[self.channel]

    def add_joint(self, state: JointState) -> None:
        """Feed one joint-state sample (thread-safe)."""
        self._one.add_joint(state)

    def process(self, frame: ChannelHistogram) -> dict | None:
        """The fused record once ``frame`` completes its measurement, else None."""
        one = self._one
        if one.expected_boot is not None and frame.boot_counter != one.expected_boot:
            check_boot_counter(one.expected_boot, frame.boot_counter)
        if frame.channel not in self.detectors:
            return None
        group = self._group
        if group and (frame.sequence != next(iter(group.values())).sequence
                      or frame.channel in group):
            self.incomplete += 1
            group.clear()
        group[frame.channel] = frame
        if len(group) < len(self.channels):
            return None
        frames = {c: group[c] for c in self.channels}
        group.clear()
        first = frames[self.channels[0]]
        t_mid, q, err = one.align(first)
        if q is None:
            self.channel = self.channels[0]
            self.last = (first.histogram(), None, None)
            return self._record(first, t_mid, None, None, {}, err)
        stack = np.zeros((9, N_BINS))           # zone z = channel z + 1; unwatched zones unused
        for c, f in frames.items():
            stack[c - 1] = f.histogram()
        fused = self.fusion.detect(stack, q, boot_counter=first.boot_counter)
        per = {z + 1: d for z, d in fused.per_zone.items()}
        self.channel = self.channels[0] if fused.zone is None else fused.zone + 1
        det = per[self.channel]
        self.last = (stack[self.channel - 1], q, det)
        rec = self._record(first, t_mid, q, det if fused.detected else None, per, None)
        if any(getattr(d, "out_of_range", False) for d in per.values()):
            rec["out_of_range"] = True
            rec.setdefault("error", "the joint state lies outside the model's sampled range")
        return rec

    def _record(self, frame, t_mid, q, det, per: dict, error: str | None) -> dict:
        rec = detection_record(frame, t_mid, q, det, error)
        rec["channel"] = None if det is None else self.channel
        rec["zones"] = {str(c): (None if per.get(c) is None or per[c].distance_m is None
                                 else round(float(per[c].distance_m), 4))
                        for c in self.channels}
        return rec
