# SPDX-License-Identifier: MIT
"""Capture store → MCAP ROS 2 bag (``tofprox export``): a sweep viewed in Foxglove or ros2 bag.

Per stored pose: the measured joint state (``q_actual``, the robot holds still while capturing)
at :data:`JOINT_RATE_HZ` over the pose's capture span, then its histograms (all 128 bins,
``first_bin`` 0), so that ``replay`` finds a joint state around every measurement. The store keeps device times only, so the bag's time base is the device clock:
``host_time_s = t_end_us / 1e6`` and the transport latency is 0; the ``start`` event says so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tofprox.errors import ConfigError
from tofprox.interfaces import DeviceInfo, ChannelHistogram, JointState, SensorConfig

__all__ = ["export_store", "JOINT_RATE_HZ"]

#: Rate of the exported joint states, Hz (above 1 / JointBuffer.max_gap_s).
JOINT_RATE_HZ = 20.0


def _device(meta: dict) -> DeviceInfo:
    return DeviceInfo(firmware_version=str(meta.get("firmware_version", "")),
                      protocol_version=str(meta.get("protocol_version", "")),
                      schema_hash=int(meta.get("schema_hash", 0)), board=str(meta.get("board", "")),
                      sensor_app_version=str(meta.get("sensor_app_version", "")),
                      sensor_serial=int(meta.get("sensor_id", 0)),
                      boot_counter=int(meta.get("boot_counter", 0)))


def export_store(store_path: str | Path, out: str | Path, progress: bool = False) -> int:
    """Write the capture store ``store_path`` as the bag ``out`` (``.mcap``); returns poses."""
    from tqdm import tqdm

    from tofprox.bag import BagWriter
    from tofprox.store import CaptureStore

    out = Path(out)
    if out.suffix != ".mcap":
        raise ConfigError(f"{out}: export writes an MCAP bag", "name the output FILE.mcap")
    if not Path(store_path).is_file():
        raise ConfigError(f"capture store {store_path} does not exist",
                          "give the .sqlite file 'tofprox sweep' wrote")
    with CaptureStore(store_path, readonly=True) as store:
        meta = store.meta
        cfg = SensorConfig(**meta["sensor_config"]) if "sensor_config" in meta else SensorConfig()
        channels = store.channels
        seq = 0
        with BagWriter(out, _device(meta), cfg, meta.get("robot"), transport_latency_s=0.0) as w:
            w.device_event("export", {"source": str(store_path), "time_base": "device clock",
                                      "grid": meta.get("grid")}, host_time_s=0.0)
            n = 0
            # In capture order (the serpentine visiting order), not pose-index order: time
            # must increase through the bag. One pose's histograms (all recorded channels) are
            # held at a time.
            order = sorted((int(r.t_start_us[0]), r.pose_index) for r in store.records()
                           if len(r.t_start_us))
            for _t, pose_index in tqdm(order, unit="pose", desc="export", disable=not progress):
                recs = [store.record(pose_index, c) for c in channels]
                rec = recs[0]
                q = np.asarray(rec.q_actual, dtype=np.float64)
                t_a, t_b = rec.t_start_us[0] / 1e6 - 0.01, rec.t_end_us[-1] / 1e6 + 0.01
                for t in np.append(np.arange(t_a, t_b, 1.0 / JOINT_RATE_HZ), t_b):
                    w.joint(JointState(t=float(t), q=q))
                for k, (t0, t1) in enumerate(zip(rec.t_start_us, rec.t_end_us)):
                    for r in recs:   # one measurement: every channel, one sequence number
                        w.histogram(ChannelHistogram(sensor=0, channel=int(r.channel),
                                                     sequence=seq, t_start_us=int(t0),
                                                     t_end_us=int(t1), host_time_s=t1 / 1e6,
                                                     first_bin=0, counts=r.hists[k],
                                                     boot_counter=rec.boot_counter))
                    seq += 1
                n += 1
    return n
