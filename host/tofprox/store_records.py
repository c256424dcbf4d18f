# SPDX-License-Identifier: MIT
"""What a capture store holds per pose: :class:`PoseRecord` (one channel's frames of a pose, as
read back), the rows written, and the channels: which may be recorded, and one pose's
histograms grouped by channel with ``n_frames`` of each checked (:meth:`CaptureStore.add_pose`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from tofprox.errors import ConfigError
from tofprox.interfaces import N_BINS, ChannelHistogram

__all__ = ["PoseRecord", "frame_counts128", "check_channels", "by_channel", "resolve_channel"]


@dataclass(frozen=True)
class PoseRecord:
    """Everything stored for one pose.

    Attributes
    ----------
    pose_index:
        Index of the pose in the sweep plan (row-major over the grid, not the visiting order).
    q_target:
        Commanded joint angles, shape ``(6,)``, rad (the grid node).
    q_actual:
        Measured joint angles after settling, shape ``(6,)``, rad.
    boot_counter:
        Device boot counter while this pose was captured.
    hists:
        ``(n_frames, 128)`` uint32 histograms of one channel (the one asked for; by default the
        detection channel).
    t_start_us, t_end_us:
        ``(n_frames,)`` int64 device capture windows, µs.
    """

    pose_index: int
    q_target: np.ndarray
    q_actual: np.ndarray
    boot_counter: int
    hists: np.ndarray
    t_start_us: np.ndarray
    t_end_us: np.ndarray
    channel: int | None = None


def frame_counts128(frame: ChannelHistogram) -> bytes:
    """The 128-bin little-endian uint32 counts of a histogram (zeros where not transferred)."""
    full = np.zeros(N_BINS, dtype="<u4")
    end = frame.first_bin + len(frame.counts)
    if frame.first_bin < 0 or end > N_BINS:
        raise ConfigError(f"frame covers bins {frame.first_bin}..{end - 1}, outside 0..127")
    full[frame.first_bin:end] = np.asarray(frame.counts, dtype=np.uint32)
    return full.tobytes()


def check_channels(channels: Any, detection: Any) -> None:
    """``meta["channels"]``: distinct channels 0..9, the detection channel among them."""
    ok = (isinstance(channels, list) and channels
          and all(isinstance(c, int) and not isinstance(c, bool) and 0 <= c <= 9
                  for c in channels) and len(set(channels)) == len(channels))
    if not ok:
        raise ConfigError(f"capture store channels {channels!r} must be distinct channels 0..9")
    if detection is not None and detection not in channels:
        raise ConfigError(f"the detection channel {detection} is not among the recorded "
                          f"channels {channels}", "record it too: add it to [sweep].channels")


def by_channel(pose_index: int, frames: Sequence[ChannelHistogram], n: int,
                channels: tuple[int, ...] | None) -> list[list[ChannelHistogram]]:
    """The frames of a pose grouped by channel (capture order kept), ``n`` per channel checked;
    ``channels`` None: an older single-channel store, the frames as one group."""
    if channels is None:
        if len(frames) != n:
            raise ConfigError(f"pose {pose_index}: {len(frames)} frames, the sweep takes {n}")
        return [list(frames)]
    groups: dict[int, list[ChannelHistogram]] = {}
    for f in frames:
        groups.setdefault(int(f.channel), []).append(f)
    if set(groups) != set(channels):
        raise ConfigError(f"pose {pose_index}: frames of channels {sorted(groups)}, the sweep "
                          f"records channels {list(channels)}")
    for c in channels:
        if len(groups[c]) != n:
            raise ConfigError(f"pose {pose_index}: {len(groups[c])} frames of channel {c}, the "
                              f"sweep takes {n}")
    return [groups[c] for c in channels]


def resolve_channel(path: Path, channel: int, channels: tuple[int, ...]) -> int:
    """``channel`` if the store at ``path`` recorded it (``channels``, () = unknown yet), else a
    one-line :class:`ConfigError` naming the channels it did record."""
    if channels and channel not in channels:
        plural = "s" if len(channels) > 1 else ""
        raise ConfigError(f"{path} did not record channel {channel}: its sweep recorded "
                          f"channel{plural} {', '.join(map(str, channels))}",
                          "choose one of those, or sweep again with [sweep].channels "
                          "including it")
    return channel
