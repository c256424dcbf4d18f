# SPDX-License-Identifier: MIT
"""``tofprox calibrate``: after each sensor power-on, take 50 frames at J_1 → h_calib."""

from __future__ import annotations

import argparse
from pathlib import Path

from tofprox.commands._common import (Settings, add_config_arg, envelope_from, eprint, load_config,
                                      model_channel, model_path_from, model_sensor_config,
                                      sim_options)
from tofprox.commands._values import (MAX_FRAMES, nonneg_int, positive_int, require_float,
                                      require_int)

# The procedure lives in tofprox.calibration; re-exported for existing imports.
from tofprox.calibration import (calibrate_with, calibrate_zones_with,  # noqa: F401
                                 calibration_path, check_model_sensor, find_calibration, j1_q)

__all__ = ["register", "calibrate_with", "calibration_path", "find_calibration"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "calibrate", help="power-on calibration: move to J_1, take 50 frames, store h_calib",
        description="The TMF8820's histogram bias changes with every power cycle (paper "
                    "§IV-D). Run this once after each power-on: the robot moves to the first "
                    "reference pose J_1 (envelope-checked), takes 50 frames, and h_calib = "
                    "M_1 − mean is stored keyed by the sensor's serial and boot counter, by default "
                    "in MODEL.calib/sensor-S/boot-N.npz next to the model. 'tofprox live' refuses "
                    "to run "
                    "without a calibration for the current boot. When the model has zone "
                    "models beside it (MODEL.zones/, from a sweep of several channels), every "
                    "zone is calibrated from the same frames, each next to its model.")
    p.add_argument("--model", type=Path, help="reference model (.npz) [live.model]")
    p.add_argument("--robot", help="'ur:HOST' or 'sim' [robot].spec")
    p.add_argument("--sensor", "--port", dest="sensor",
                   help="serial port, URL or 'sim' [sensor].spec")
    p.add_argument("-o", "--out", type=Path,
                   help="calibration file of the model's own channel (default "
                        "MODEL.calib/sensor-S/boot-N.npz; zone models' always beside them)")
    p.add_argument("--n-frames", type=positive_int, help="frames at J_1 [calibrate.n_frames] (50)")
    p.add_argument("--allow-other-sensor", action="store_true", default=None,
                   help="calibrate a model swept with another sensor serial (refused by default)")
    p.add_argument("--seed", type=nonneg_int, help="simulator seed [sim.seed] (0)")
    add_config_arg(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tofprox.backends import open_backends
    from tofprox.errors import ConfigError
    from tofprox.method import ReferenceModel
    from tofprox.zone_models import available_zones, load_zone_models

    s = Settings(args, load_config(args.config))
    # Every value is checked before the robot moves.
    n_frames = require_int(s.get("calibrate.n_frames", 50, flag="n_frames"), "calibrate.n_frames", 1,
                           MAX_FRAMES)
    settle_s = require_float(s.get("calibrate.settle_s", 1.0), "calibrate.settle_s", 0.0)
    speed = require_float(s.get("calibrate.speed", 0.5), "calibrate.speed", 0.0, lo_open=True)
    accel = require_float(s.get("calibrate.accel", 0.5), "calibrate.accel", 0.0, lo_open=True)
    timeout_s = require_float(s.get("robot.connect_timeout_s", 5.0), "robot.connect_timeout_s",
                              0.0, lo_open=True)
    model_path = model_path_from(s)
    model = ReferenceModel.load(model_path)
    envelope = envelope_from(s)
    channel = model_channel(model, s)
    models = {channel: (model_path, model)}
    if len(available_zones(model_path, model)) > 1:   # a sweep of several zones: all of them
        models.update(load_zone_models(model_path, model))
    with open_backends(s.get("robot.spec", flag="robot", required=True),
                       s.get("sensor.spec", flag="sensor", required=True), envelope=envelope,
                       **sim_options(s),
                       connect_timeout_s=timeout_s) as b:
        info = b.sensor.hello()
        check_model_sensor(model, info.sensor_serial, str(model_path),
                           bool(s.get("live.allow_other_sensor", False, flag="allow_other_sensor")))
        cfg = model_sensor_config(model, s)
        unsent = [c for c in models if not cfg.channel_mask >> c & 1]
        if unsent:
            raise ConfigError(f"the sweep's channel mask 0x{cfg.channel_mask:03x} does not "
                              f"select channel {', '.join(map(str, unsent))}",
                              "rebuild the zone models from the sweep that recorded them")
        b.sensor.configure(cfg)
        calibs = calibrate_zones_with({c: m for c, (_, m) in models.items()}, b.robot,
                                      b.sensor, b.clock, settle_s=settle_s, speed=speed,
                                      accel=accel, n_frames=n_frames,
                                      latency_s=b.transport_latency_s(cfg.i2c_khz, min(models)),
                                      progress=True, say=eprint)
    for c, calib in calibs.items():
        path = models[c][0]
        out = Path((s.get("calibrate.out", flag="out") if c == channel else None)
                   or calibration_path(path, calib.boot_counter, info.sensor_serial))
        out.parent.mkdir(parents=True, exist_ok=True)
        calib.save(out)
        eprint(f"calibration for sensor {info.sensor_serial}, boot {calib.boot_counter}, "
               f"channel {c} → {out}")
    return 0
