# SPDX-License-Identifier: MIT
"""Shared helpers of the subcommands: ``--config``, and builders from settings to objects.

Every command takes ``--config FILE.toml`` (or a preset name) as an alternative to flags; a flag
given on the command line overrides the same setting in the file. Loading and validation live
in :mod:`tofprox.settings`. Angles in configs are in degrees (``*_deg`` keys).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from tofprox.errors import ConfigError
from tofprox.interfaces import SensorConfig
from tofprox.model_meta import model_store_meta
from tofprox.settings import Settings, load_config

__all__ = ["add_config_arg", "load_config", "Settings", "sensor_config", "envelope_from",
           "grid_from", "sweep_settings_from", "eprint", "model_sensor_config",
           "model_channel", "model_store_meta", "detection_params",
           "sim_options", "model_path_from"]


def eprint(*args: object) -> None:
    """Print to stderr (progress and status; stdout is for results / JSON lines)."""
    print(*args, file=sys.stderr, flush=True)


def add_config_arg(parser: argparse.ArgumentParser) -> None:
    """Add ``--config FILE``."""
    parser.add_argument("--config", metavar="FILE.toml", type=Path,
                        help="TOML config file, or the name of a preset shipped with tofprox "
                             "('tofprox presets' lists them); flags given on the command line "
                             "override it. Unknown sections or keys are refused.")


def _deg_list(section: dict, key: str, n: int | None, where: str) -> list[float]:
    if key not in section:
        raise ConfigError(f"config: [{where}] needs {key}")
    value = section[key]
    if not isinstance(value, list) or not all(isinstance(x, (int, float))
                                              and not isinstance(x, bool) for x in value):
        raise ConfigError(f"config: [{where}].{key} must be a list of numbers (degrees)")
    if n is not None and len(value) != n:
        raise ConfigError(f"config: [{where}].{key} needs {n} values, has {len(value)}")
    if not all(math.isfinite(x) for x in value):
        raise ConfigError(f"config: [{where}].{key} holds a NaN or infinite value",
                          "give finite angles in degrees")
    return [math.radians(float(x)) for x in value]


def sensor_config(settings: Settings, channels=None) -> SensorConfig:
    """The :class:`SensorConfig` from ``[sensor]`` (defaults: the paper's setup).

    ``channels``: the channels that must be streamed (a sweep's recorded channels); the default
    channel mask selects exactly them (else the detection channel), and an explicit
    ``[sensor].channel_mask`` that leaves one out is refused.
    """
    s = settings.section("sensor")
    d = SensorConfig()
    channel = int(settings.get("sensor.channel", 5, flag="channel"))
    need = sorted(set(channels) if channels else {channel})
    mask = int(s.get("channel_mask", sum(1 << c for c in need)))
    left_out = [c for c in need if not mask >> c & 1] if channels else []
    if left_out:
        raise ConfigError(f"[sensor].channel_mask 0x{mask:03x} does not select channel "
                          f"{', '.join(map(str, left_out))}, which the sweep records",
                          "remove channel_mask (it then selects the recorded channels) or add "
                          "those bits")
    try:
        return SensorConfig(period_ms=int(s.get("period_ms", d.period_ms)),
                            kilo_iterations=int(s.get("kilo_iterations", d.kilo_iterations)),
                            spad_map=int(s.get("spad_map", d.spad_map)),
                            short_range=bool(s.get("short_range", d.short_range)),
                            first_bin=int(s.get("first_bin", d.first_bin)),
                            last_bin=int(s.get("last_bin", d.last_bin)),
                            channel_mask=mask,
                            i2c_khz=int(s.get("i2c_khz", d.i2c_khz)))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"config: bad value in [sensor]: {exc}") from exc


def envelope_from(settings: Settings):
    """The :class:`tofprox.sweep.Envelope` from ``[envelope]`` (required: no default box)."""
    from tofprox.commands._values import require_float
    from tofprox.sweep import Envelope

    e = settings.section("envelope")
    if not e:
        raise ConfigError("config has no [envelope]: the joint box the robot may move in",
                          "add [envelope] min_deg, max_deg, max_speed, max_accel (see "
                          "'tofprox presets sweep')")
    return Envelope(q_min=tuple(_deg_list(e, "min_deg", 6, "envelope")),
                    q_max=tuple(_deg_list(e, "max_deg", 6, "envelope")),
                    max_speed=require_float(e.get("max_speed", 1.0), "envelope.max_speed"),
                    max_accel=require_float(e.get("max_accel", 1.0), "envelope.max_accel"))


def grid_from(settings: Settings):
    """The :class:`tofprox.sweep.Grid` from ``[grid]`` (joints are 1-based, q1..q6)."""
    from tofprox.sweep import Grid

    g = settings.section("grid")
    if not g:
        raise ConfigError("config has no [grid]", "see 'tofprox presets sweep' for the paper's grid")
    joints = g.get("joints")
    if not isinstance(joints, list) or not all(isinstance(j, int) and 1 <= j <= 6 for j in joints):
        raise ConfigError("config: [grid].joints must list joint numbers 1..6 (q4, q5, q6 = "
                          "[4, 5, 6])")
    n = len(joints)
    start, stop, step = (g.get(k) for k in ("start_deg", "stop_deg", "step_deg"))
    if all(isinstance(v, list) and len(v) == n for v in (start, stop, step)):
        for j, a, b, st in zip(joints, start, stop, step):
            steps = (b - a) / st
            if steps < -1e-9 or abs(steps - round(steps)) > 1e-6:
                raise ConfigError(f"config: [grid] q{j}: {a:g}°..{b:g}° is not a whole number of "
                                  f"{st:g}° steps ({steps:.3f})",
                                  f"set stop_deg to {a + math.floor(max(steps, 0)) * st:g}° or "
                                  "change step_deg")
    return Grid.from_range([j - 1 for j in joints], _deg_list(g, "start_deg", n, "grid"),
                           _deg_list(g, "stop_deg", n, "grid"), _deg_list(g, "step_deg", n, "grid"),
                           _deg_list(g, "base_deg", 6, "grid"))


def sweep_settings_from(settings: Settings):
    """The :class:`tofprox.sweep.SweepSettings` from ``[sweep]`` and ``[sensor].channel``.

    The channels recorded are ``--channels`` / ``[sweep].channels``, by default all nine zones
    (one sweep, a model per zone; the detection channel is one of them).
    """
    from tofprox.sweep import SweepSettings

    s = settings.section("sweep")
    d = SweepSettings()
    from tofprox.commands._values import MAX_FRAMES, ZONES, require_float, require_int

    return SweepSettings(
        speed=require_float(s.get("speed", d.speed), "sweep.speed", 0.0, lo_open=True),
        accel=require_float(s.get("accel", d.accel), "sweep.accel", 0.0, lo_open=True),
        settle_s=require_float(s.get("settle_s", d.settle_s), "sweep.settle_s", 0.0),
        n_frames=require_int(settings.get("sweep.n_frames", d.n_frames, flag="n_frames"),
                             "sweep.n_frames", 1, MAX_FRAMES),
        channel=require_int(settings.get("sensor.channel", d.channel, flag="channel"),
                            "sensor.channel", 0, 9),
        frame_rate_hz=require_float(s.get("frame_rate_hz", d.frame_rate_hz),
                                    "sweep.frame_rate_hz", 0.0, lo_open=True),
        position_tol=require_float(s.get("position_tol", d.position_tol), "sweep.position_tol",
                                   0.0, lo_open=True),
        channels=tuple(settings.get("sweep.channels", list(ZONES), flag="channels")))


#: The model file commands look for when none is given (what 'build-model reference.sqlite' writes).
DEFAULT_MODEL = Path("reference.npz")


def model_path_from(settings: Settings) -> Path:
    """``--model`` / ``[live].model``, else ./reference.npz if it exists (said on stderr)."""
    given = settings.get("live.model", flag="model")
    if given is not None:
        return Path(given)
    if DEFAULT_MODEL.is_file():
        eprint(f"model: {DEFAULT_MODEL} (default; --model chooses another)")
        return DEFAULT_MODEL
    raise ConfigError("no reference model given, and ./reference.npz does not exist",
                      "pass --model MODEL.npz (from 'tofprox build-model'), or set [live].model")


def model_calibration(settings: Settings, model, model_path: Path, device,
                      explicit: bool = True):
    """The calibration for ``device`` (a HELLO's :class:`~tofprox.interfaces.DeviceInfo`).

    Refuses, unless ``--allow-other-sensor`` / ``[live].allow_other_sensor``, a model or
    calibration of another sensor serial; ``--calibration`` / ``[live].calibration`` names the
    file (``explicit``: it is this model's; a zone model's is always looked up), else it is
    looked up by serial and boot counter.
    """
    from tofprox.calibration import check_model_sensor, find_calibration

    allow = bool(settings.get("live.allow_other_sensor", False, flag="allow_other_sensor"))
    check_model_sensor(model, device.sensor_serial, str(model_path), allow)
    given = settings.get("live.calibration", flag="calibration") if explicit else None
    return find_calibration(model_path, device.boot_counter, given, device.sensor_serial, allow)


def model_sensor_config(model, settings: Settings) -> SensorConfig:
    """The sensor configuration the model's sweep used (falls back to ``[sensor]``).

    Calibration and live detection must measure exactly as the reference sweep did.
    """
    stored = model_store_meta(model).get("sensor_config")
    if isinstance(stored, dict):
        return SensorConfig(**stored)
    return sensor_config(settings)


def model_channel(model, settings: Settings) -> int:
    """The channel the model was built from (``metadata["channel"]``), else the detection
    channel of its sweep, else ``[sensor].channel``."""
    from tofprox.zone_models import model_channel_of

    own = model_channel_of(model)
    if own is not None:
        return own
    return int(settings.get("sensor.channel", 5, flag="channel"))


def detection_params(settings: Settings):
    """:class:`tofprox.method.DetectionParams` with overrides from ``[detection]``."""
    from tofprox.method import DetectionParams

    overrides = settings.section("detection")
    try:
        return DetectionParams(**{k: (tuple(v) if isinstance(v, list) else v)
                                  for k, v in overrides.items()})
    except TypeError as exc:
        raise ConfigError(f"config: bad [detection] setting: {exc}") from exc


def sim_options(settings: Settings) -> dict:
    """Simulator options for :func:`tofprox.backends.open_backends` from flags / ``[sim]``."""
    return {"seed": int(settings.get("sim.seed", 0, flag="seed")),
            "power_cycles": int(settings.get("sim.power_cycles", 0))}
