# SPDX-License-Identifier: MIT
"""``tofprox live``: frames + joint states → detections, one JSON line per frame."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tofprox.commands._common import (Settings, add_config_arg, detection_params, eprint,
                                      load_config, model_calibration, model_channel,
                                      model_path_from, model_sensor_config, sim_options)
from tofprox.commands._values import (channel_list, nonneg_int, positive_int, require_float,
                                      require_int)

__all__ = ["register", "add_detection_args", "make_detector", "make_processor", "Views"]

_FIELDS = ("Each line: {\"t\": host time (s) of the middle of the frame's capture window, "
           "\"seq\": frame sequence, \"boot_counter\", \"q\": the 6 joint angles (rad) "
           "interpolated at t, \"distance_m\": closest detected object (m) or null, "
           "\"segments\": [{first_bin, last_bin, peak_bin, distance_m}], optional "
           "\"out_of_range\": true, \"error\": why q or detection is missing}; with --zones "
           "one line per measurement, distance_m and segments of the closest zone, plus "
           "\"channel\": that zone (1..9) or null and \"zones\": {channel: distance_m or null}.")


def add_detection_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", type=Path, help="reference model (.npz) [live.model]")
    p.add_argument("--calibration", type=Path,
                   help="calibration file (default: MODEL.calib/boot-N.npz for the device's "
                        "current boot N) [live.calibration]")
    p.add_argument("--plot", action="store_true",
                   help="show a live plot: histogram, expected band μ±3σ, flagged bins, "
                        "distance")
    p.add_argument("--plot-out", type=Path, metavar="FILE.png",
                   help="headless: write a PNG at the end (distance over time, one frame with "
                        "its expected band) [live.plot_out]")
    p.add_argument("--foxglove", nargs="?", const="127.0.0.1:8765", metavar="HOST:PORT",
                   help="serve a live view for Foxglove (ws://HOST:PORT, default "
                        "127.0.0.1:8765): histogram with the expected band and flagged bins, "
                        "distance, joint states, a marker of the object [live.foxglove]")
    p.add_argument("--allow-other-sensor", action="store_true", default=None,
                   help="use a model or calibration made with another sensor serial (refused "
                        "by default: a board swap changes the histograms) [live.allow_other_sensor]")
    p.add_argument("--method", choices=("paper", "tofprox"), default=None,
                   help="detector: the paper's method, exact (default), or tofprox's own "
                        "(displacement interpolation, ambient-aware variance, excess peak, planar "
                        "map; see docs) [live.method]")
    p.add_argument("--k-of-n", metavar="K/N", default=None,
                   help="temporal filter: report an object only when K of the last N frames "
                        "detected one (adds K-1 frames of latency; e.g. 3/5) [live.k_of_n]")
    p.add_argument("--zones", type=channel_list, metavar="LIST",
                   help="detect in several zones and report the closest object and its zone: "
                        "'all' (zones 1..9) or e.g. '4,5,6'; each needs its model (MODEL.npz "
                        "and MODEL.zones/, built from a sweep of those channels) and "
                        "calibration. Default: the model's one zone, as the paper [live.zones]")
    p.add_argument("--max-frames", type=positive_int, help="stop after this many frames")
    add_config_arg(p)


class _DetectionSink:
    def __init__(self, writer) -> None:
        self.update = writer.detection


class Views:
    """The optional sinks of detection records: --plot window, --plot-out PNG, --foxglove."""

    def __init__(self, args: argparse.Namespace, settings: Settings, model, proc) -> None:
        self.sinks: list = []
        if getattr(args, "plot", False):
            from tofprox.liveplot import LivePlot

            self.sinks.append(LivePlot(model, proc))
        out = settings.get("live.plot_out", flag="plot_out")
        if out is not None:
            from tofprox.liveplot import PlotFile

            self.sinks.append(PlotFile(out, model, proc))
        fox = settings.get("live.foxglove", flag="foxglove")
        if fox is not None:
            from tofprox.foxview import FoxgloveView

            view = FoxgloveView(model, proc, fox)
            eprint(f"foxglove: serving on {view.url} (Foxglove → Open connection)")
            self.sinks.append(view)

    def add(self, sink) -> None:
        self.sinks.append(sink)

    def update(self, rec: dict) -> None:
        for s in self.sinks:
            s.update(rec)

    def close(self) -> None:
        for s in self.sinks:
            close = getattr(s, "close", None)
            if close is not None:
                close()


def make_detector(model, calibration, settings: Settings):
    """The detector of ``--method`` [live.method] (default the paper's), behind a k-of-n filter
    when ``--k-of-n`` [live.k_of_n] is given."""
    from tofprox.method import DEFAULT_DETECTOR, KOfNDetector, TofproxParams, parse_k_of_n
    from tofprox.method import make_detector as make

    name = settings.get("live.method", DEFAULT_DETECTOR, flag="method")
    params = detection_params(settings)
    det = make(name, model, TofproxParams(base=params) if name == "tofprox" else params, calibration)
    kn = settings.get("live.k_of_n", flag="k_of_n")
    if kn is None:
        return det
    k, n = parse_k_of_n(kn)
    return det if (k, n) == (1, 1) else KOfNDetector(det, k, n)


def make_processor(settings: Settings, model, model_path: Path, device, latency_of,
                   sensor_config=None):
    """The :class:`~tofprox.live.LiveProcessor` of the model's channel, or with ``--zones``
    [live.zones] a :class:`~tofprox.live_zones.ZoneProcessor` over the zone models; each with
    the calibration for ``device``'s serial and boot. ``latency_of(channel)`` gives the
    transport latency, s, of a channel (the lowest watched one aligns the time);
    ``sensor_config``: the measurement configuration, checked to stream every zone."""
    from tofprox.errors import ConfigError
    from tofprox.live import LiveProcessor
    from tofprox.live_zones import ZoneProcessor
    from tofprox.timesync import ClockSync
    from tofprox.zone_models import load_zone_models

    zones = settings.get("live.zones", flag="zones")
    if zones is None:
        channel = model_channel(model, settings)
        return LiveProcessor(make_detector(model, model_calibration(settings, model, model_path,
                                                                    device), settings),
                             channel, expected_boot=device.boot_counter,
                             sync=ClockSync(latency_s=latency_of(channel)))
    models = load_zone_models(model_path, model, zones)
    if sensor_config is not None:
        unsent = [c for c in models if not sensor_config.channel_mask >> c & 1]
        if unsent:
            raise ConfigError(f"the sweep's channel mask 0x{sensor_config.channel_mask:03x} does "
                              f"not stream zone {', '.join(map(str, unsent))}",
                              "watch the zones the sweep recorded")
    detectors = {c: make_detector(m, model_calibration(settings, m, path, device,
                                                       explicit=path == Path(model_path)),
                                  settings)
                 for c, (path, m) in models.items()}
    return ZoneProcessor(detectors, expected_boot=device.boot_counter,
                         sync=ClockSync(latency_s=latency_of(min(detectors))))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "live", help="detect objects live; prints one JSON line per frame",
        description="Read frames from the sensor and joint states from the robot (RTDE receive, "
                    "at its rate), map each frame's device timestamps to host time (estimated "
                    "offset and drift), interpolate the joint state at the middle of its "
                    "capture window, detect, and print one JSON line per frame. Refuses to run "
                    "when the sensor has been power-cycled since calibration. " + _FIELDS)
    add_detection_args(p)
    p.add_argument("--robot", help="'ur:HOST' or 'sim' [robot].spec")
    p.add_argument("--sensor", "--port", dest="sensor",
                   help="serial port, URL or 'sim' [sensor].spec")
    p.add_argument("--record", type=Path,
                   help="also record measurements, joint states and detections: FILE.mcap (ROS 2 "
                        "bag; Foxglove), DIR (rosbag2 directory) or FILE.jsonl")
    p.add_argument("--seed", type=nonneg_int, help="simulator seed [sim.seed] (0)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tofprox.backends import open_backends
    from tofprox.live import JointSampler, SimJointFeed, run_live
    from tofprox.method import ReferenceModel
    from tofprox.recording import open_writer

    s = Settings(args, load_config(args.config))
    max_frames = s.get("live.max_frames", flag="max_frames")
    max_frames = None if max_frames is None else require_int(max_frames, "live.max_frames", 1)
    timeout_s = require_float(s.get("robot.connect_timeout_s", 5.0), "robot.connect_timeout_s",
                              0.0, lo_open=True)
    model_path = model_path_from(s)
    model = ReferenceModel.load(model_path)
    robot_spec = s.get("robot.spec", flag="robot", required=True)
    sensor_spec = s.get("sensor.spec", flag="sensor", required=True)
    with open_backends(robot_spec, sensor_spec, **sim_options(s), control=False,
                       connect_timeout_s=timeout_s) as b:
        info = b.sensor.hello()
        cfg = model_sensor_config(model, s)
        latency = s.get("live.latency_s")
        latency = None if latency is None else require_float(latency, "live.latency_s", 0.0)

        def latency_of(channel: int) -> float:
            return latency if latency is not None else float(b.transport_latency_s(cfg.i2c_khz,
                                                                                  channel))

        proc = make_processor(s, model, model_path, info, latency_of, cfg)
        b.sensor.configure(cfg)
        latency = proc.sync.latency_s
        views = Views(args, s, model, proc)  # before the writer: a busy port creates no file
        writer = (open_writer(args.record, info, cfg, robot_spec, transport_latency_s=latency,
                              monotonic=b.clock.now) if args.record else None)
        if writer:
            views.add(_DetectionSink(writer))
        sampler = None
        feed = None
        scenario = None
        if b.simulated:
            from tofprox.simscenario import SimScenario

            scenario = SimScenario.from_config(s.section("sim"))
            scenario.start(b)
            feed = SimJointFeed(b.world.q_at, rate_hz=125.0, start=b.clock.now())
        else:
            sampler = JointSampler(b.robot, proc.add_joint,
                                   on_sample=writer.joint if writer else None).start()

        def before(frame):
            if sampler is not None:
                sampler.check()
            if scenario is not None:
                scenario.update(b.world, b.clock.now())
            if feed is not None:
                for state in feed.pump(b.clock.now()):
                    proc.add_joint(state)
                    if writer:
                        writer.joint(state)
            if writer:
                writer.histogram(frame)

        zones = getattr(proc, "channels", None)
        eprint(f"live: model {model_path}" + (f", zones {', '.join(map(str, zones))} fused"
                                               if zones else "")
               + f", calibration for boot {info.boot_counter}; Ctrl-C stops")
        try:
            run_live(b.sensor.histograms(), proc, out=sys.stdout,
                     max_frames=max_frames, before_frame=before,
                     on_record=views.update)
        finally:
            views.close()
            if sampler is not None:
                sampler.stop()
            if writer:
                writer.close()
    return 0
