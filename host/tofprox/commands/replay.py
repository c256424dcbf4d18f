# SPDX-License-Identifier: MIT
"""``tofprox replay``: ``live`` on a recording instead of a device."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tofprox.commands._common import Settings, eprint, load_config, model_path_from
from tofprox.commands.live import _FIELDS, Views, add_detection_args, make_processor

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay", help="run live detection on a recording (from 'stream/live --record')",
        description="Feed a recording's frames and joint states, in their recorded order, "
                    "through the same time alignment and detector as 'tofprox live'. The "
                    "calibration must belong to the boot the recording was made in. " + _FIELDS)
    p.add_argument("file", type=Path,
                   help="recording (.mcap bag, rosbag2 directory, or .jsonl / .jsonl.gz)")
    add_detection_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tofprox.errors import ConfigError
    from tofprox.interfaces import ChannelHistogram
    from tofprox.live import run_live
    from tofprox.method import ReferenceModel
    from tofprox.recording import open_recording
    from tofprox.timesync import readout_latency_s

    s = Settings(args, load_config(args.config))
    model_path = model_path_from(s)
    model = ReferenceModel.load(model_path)
    rec = open_recording(args.file)
    latency = s.get("live.latency_s")

    def latency_of(channel: int) -> float:
        # The recorder's latency is that of the channel it aligned with (the lowest watched).
        if latency is not None:
            return float(latency)
        if rec.transport_latency_s is not None:
            return float(rec.transport_latency_s)
        return readout_latency_s(rec.config.i2c_khz, channel)

    proc = make_processor(s, model, model_path, rec.device, latency_of)
    views = Views(args, s, model, proc)
    seen = {"joints": 0, "channels": set()}

    def gen():
        # Recorded order: the joint samples before a frame are exactly those live had.
        for ev in rec.events():
            if isinstance(ev, ChannelHistogram):
                seen["channels"].add(ev.channel)
                yield ev  # before the first joint sample: a record with "q": null, as live
            else:
                seen["joints"] += 1
                proc.add_joint(ev)

    try:
        n = run_live(gen(), proc, out=sys.stdout, max_frames=args.max_frames,
                     on_record=views.update)
    finally:
        views.close()
    zones = getattr(proc, "channels", None)
    if zones and not n and seen["channels"] and not set(zones) <= seen["channels"]:
        raise ConfigError(f"{args.file} holds histograms of channel "
                          f"{', '.join(map(str, sorted(seen['channels'])))} only, not of zone "
                          f"{', '.join(map(str, sorted(set(zones) - seen['channels'])))}",
                          "replay without --zones, or record with a model of all zones "
                          "('tofprox live --zones all --record FILE.mcap')")
    if n and not seen["joints"]:
        raise ConfigError(f"{args.file} holds no joint states, so its measurements cannot be "
                          "matched to a robot pose", "record with a robot: 'tofprox stream "
                          "--robot ur:HOST --record FILE.mcap' or 'tofprox live --record FILE.mcap'")
    if rec.truncated:
        eprint(f"note: {args.file} was cut short (a crash while recording); replayed everything "
               "up to the last complete chunk or line")
    dropped = proc.dropped_timestamps
    eprint(f"replay: {n} frames" + (f"; {dropped} non-finite timestamps dropped "
                                    f"(frames: {proc.sync.rejected}, joint samples: "
                                    f"{proc.joints.rejected})" if dropped else ""))
    return 0
