# SPDX-License-Identifier: MIT
"""Power-on calibration as a procedure: move to J_1, take frames, compute h_calib, find it again.

The TMF8820's histogram bias changes with every power cycle (paper §IV-D). After each power-on
the robot moves to the first reference pose J_1, ``n_frames`` frames are taken, and the
calibration (:func:`tofprox.method.calibrate`) is stored keyed by the sensor's serial and boot
counter, by default in ``MODEL.calib/boot-N.npz``. ``tofprox calibrate`` is the command over it.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["calibration_path", "find_calibration", "j1_q", "calibrate_with", "calibrate_zones_with",
           "check_model_sensor", "model_sensor_serial"]


def calibration_path(model_path: Path, boot_counter: int, sensor_serial: int | None = None) -> Path:
    """Default calibration file of ``model_path`` for this sensor and boot.

    ``MODEL.calib/sensor-S/boot-N.npz``; without a serial the older ``MODEL.calib/boot-N.npz``.
    """
    folder = Path(model_path).with_name(Path(model_path).stem + ".calib")
    if sensor_serial is not None:
        folder = folder / f"sensor-{int(sensor_serial)}"
    return folder / f"boot-{int(boot_counter)}.npz"


def model_sensor_serial(model) -> int | None:
    """The serial of the sensor the model's reference sweep was captured with (or None)."""
    from tofprox.model_meta import model_store_meta

    sid = model_store_meta(model).get("sensor_id")
    return None if sid is None else int(sid)


def check_model_sensor(model, sensor_serial: int, model_path: str = "MODEL",
                       allow_other: bool = False) -> None:
    """Refuse a model swept with another sensor (:class:`DeviceError`) unless ``allow_other``.

    A reference model holds one sensor's histograms on one mount (its crosstalk, gain and
    timing); another board's readings against it give false detections.
    """
    from tofprox.errors import DeviceError

    swept = model_sensor_serial(model)
    if swept is None or int(swept) == int(sensor_serial) or allow_other:
        return
    raise DeviceError(
        f"the model {model_path} was swept with sensor serial {swept}, but the connected "
        f"sensor is serial {sensor_serial}: its histograms differ, detections would be wrong",
        "sweep and build a model with this sensor, or pass --allow-other-sensor if you know "
        "the boards are interchangeable")


def find_calibration(model_path: Path, boot_counter: int, explicit: Path | None = None,
                     sensor_serial: int | None = None, allow_other_sensor: bool = False):
    """Load the calibration for this sensor and boot, or raise :class:`DeviceError` saying why.

    Looks for ``MODEL.calib/sensor-S/boot-N.npz``, then the older ``MODEL.calib/boot-N.npz``.
    A calibration whose recorded serial is another sensor's is refused unless
    ``allow_other_sensor``; so is one of another boot.
    """
    from tofprox.errors import DeviceError
    from tofprox.live import check_boot_counter
    from tofprox.method import Calibration

    if explicit:
        path = Path(explicit)
    else:
        path = calibration_path(model_path, boot_counter, sensor_serial)
        legacy = calibration_path(model_path, boot_counter)
        if not path.is_file() and legacy.is_file():
            path = legacy
    if not path.is_file():
        folder = calibration_path(model_path, 0).parent
        seen = (sorted(str(p.relative_to(folder)) for p in folder.rglob("boot-*.npz"))
                if folder.is_dir() else [])
        raise DeviceError(
            f"no calibration for the sensor's current boot (serial {sensor_serial}, boot "
            f"counter {boot_counter}; looked for {path}; found {', '.join(seen) or 'none'}). "
            "The sensor was power-cycled (or swapped) since the last calibration, so its "
            "histogram bias is unknown",
            f"run 'tofprox calibrate --model {model_path}' (moves the robot to J_1 and takes 50 "
            "frames), then start again")
    calib = Calibration.load(path)
    serial = calib.metadata.get("sensor_serial")
    if (serial is not None and sensor_serial is not None and int(serial) != int(sensor_serial)
            and not allow_other_sensor):
        raise DeviceError(
            f"the calibration {path} belongs to sensor serial {serial}, but the connected sensor "
            f"is serial {sensor_serial} (equal boot counters do not make it the same sensor)",
            f"run 'tofprox calibrate --model {model_path}' with this sensor, or pass "
            "--allow-other-sensor")
    check_boot_counter(calib.boot_counter, boot_counter, str(model_path))
    return calib


def j1_q(model) -> np.ndarray:
    """The full 6-joint J_1 of ``model`` (the first reference pose), rad."""
    from tofprox.model_meta import model_store_meta
    from tofprox.errors import ConfigError

    meta = getattr(model, "metadata", {}) or {}
    if meta.get("first_pose_q") is not None:
        return np.asarray(meta["first_pose_q"], dtype=np.float64)
    base = (model_store_meta(model).get("grid") or {}).get("base_q")
    if base is None:
        raise ConfigError("the model's metadata has neither J_1 nor the sweep's base pose",
                          "rebuild the model with 'tofprox build-model' from a tofprox sweep")
    q = np.array(base, dtype=np.float64)
    q[list(model.joint_indices)] = np.asarray(model.j1, dtype=np.float64)
    return q


def calibrate_with(model, robot, sensor, clock, settle_s: float, speed: float, accel: float,
                   n_frames: int, channel: int, latency_s: float = 0.0,
                   position_tol: float = 0.01, progress: bool = False,
                   say: Callable[[str], None] | None = None):
    """Move to J_1, take ``n_frames`` frames of ``channel`` started after settling, calibrate.

    :func:`calibrate_zones_with` for one model; returns its :class:`Calibration`.
    """
    return calibrate_zones_with({int(channel): model}, robot, sensor, clock, settle_s, speed,
                                accel, n_frames, latency_s, position_tol, progress,
                                say)[int(channel)]


def calibrate_zones_with(models: dict, robot, sensor, clock, settle_s: float, speed: float,
                         accel: float, n_frames: int, latency_s: float = 0.0,
                         position_tol: float = 0.01, progress: bool = False,
                         say: Callable[[str], None] | None = None) -> dict:
    """Move to J_1 once, take ``n_frames`` measurements of every channel of ``models``
    ({channel: ReferenceModel} of one sweep), started after settling; one calibration each.

    ``latency_s``: fixed ``t_end_us`` → reception delay of the lowest channel (see
    :class:`ClockSync`). ``position_tol``: largest |q − J_1| (rad) after settling and during
    the capture; a protective stop or a push in between raises :class:`RobotError` and stores
    nothing. ``say``: called with a line announcing the move before the robot moves (the
    command prints it); ``progress``: a tqdm bar over the measurements. Returns
    {channel: Calibration}.
    """
    from tqdm import tqdm

    from tofprox.errors import ConfigError
    from tofprox.method import calibrate
    from tofprox.sweep import capture_frames, check_held
    from tofprox.timesync import ClockSync

    channels = sorted(int(c) for c in models)
    info = sensor.hello()
    q1 = j1_q(models[channels[0]])
    for c in channels[1:]:
        if not np.allclose(j1_q(models[c]), q1, rtol=0, atol=1e-9):
            raise ConfigError(f"the models of channels {channels[0]} and {c} have different "
                              "first reference poses J_1 (not one sweep)",
                              "rebuild the zone models from one store with 'tofprox build-model'")
    if say is not None:
        here = np.asarray(robot.joint_state().q, dtype=np.float64)
        say("calibrate: the robot moves to J_1 = ("
            + ", ".join(f"{math.degrees(x):.1f}" for x in q1) + f")° at {speed:g} rad/s "
            f"(largest joint move {math.degrees(float(np.max(np.abs(q1 - here)))):.1f}°), "
            f"settles {settle_s:g} s, then takes {n_frames} frames; Ctrl-C stops it")
    robot.move_to(q1, speed, accel)
    clock.sleep(settle_s)
    q_settled = np.asarray(robot.joint_state().q, dtype=np.float64)
    check_held(robot, q1, position_tol, "calibration at J_1 (after settling)")
    bar = tqdm(total=n_frames, unit="frame", desc="calibrate", disable=not progress,
               dynamic_ncols=True, file=sys.stderr)

    def counted():
        for f in sensor.histograms():
            if f.channel == channels[-1] and bar.n < n_frames:
                bar.update(1)
            yield f

    with bar:
        frames = capture_frames(counted(), n_frames, channels, clock.now(),
                                ClockSync(latency_s=latency_s), info.boot_counter)
    check_held(robot, q_settled, position_tol, "calibration at J_1")
    meta = {"sensor_serial": int(info.sensor_serial), "boot_counter": int(info.boot_counter),
            "firmware_version": info.firmware_version}
    out = {}
    for c in channels:
        hists = np.stack([f.histogram() for f in frames if f.channel == c])
        out[c] = calibrate(models[c], hists, info.boot_counter,
                           metadata=dict(meta, channel=c,
                                         model_sensor_serial=model_sensor_serial(models[c])))
    return out
