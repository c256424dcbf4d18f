# SPDX-License-Identifier: MIT
"""The settings layer: TOML config files and presets, validated before anything runs.

A config is a TOML file of sections (``[sweep]``, ``[sensor]``, ...). :data:`SCHEMA` lists every
known section and key with its type and range; :func:`load_config` refuses an unknown section or
key (naming the closest known one), a value of the wrong type or out of range, at load time,
before any connection, motion or long run. Flags given on the command line override the file
(:class:`Settings`) and are checked against the same rules. Angles in configs are degrees
(``*_deg`` keys), joints are numbered q1..q6 as on the teach pendant.

``--config NAME`` also accepts a preset shipped with the package (:func:`preset_names`), e.g.
``--config sim-sweep``; ``tofprox presets`` lists them and prints one to copy and edit.

>>> spec = SCHEMA["sweep"]["n_frames"]
>>> spec.check(50, "[sweep].n_frames")
50
>>> try:
...     validate({"sweeep": {}}, "my.toml")
... except ConfigError as exc:
...     print(exc.message)
my.toml: unknown section [sweeep] (did you mean [sweep]?)
"""

from __future__ import annotations

import argparse
import difflib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Iterable

from tofprox._toml import tomllib
from tofprox.errors import ConfigError

__all__ = ["Key", "SCHEMA", "Settings", "load_config", "validate", "check_known", "closest",
           "preset_names", "preset_text"]

_PRESET_PACKAGE = "tofprox.presets"


@dataclass(frozen=True)
class Key:
    """One config key: its type, range and what it means.

    ``kind``: "int", "float" (ints accepted), "bool", "str", "path", "table", "any",
    "list[int]", "list[float]", "list[table]". ``lo``/``hi``: inclusive bounds (also per list
    element); ``length``: required list length; ``why``: appended to a range error.
    """

    kind: str
    lo: float | None = None
    hi: float | None = None
    length: int | None = None
    why: str = ""
    unit: str = ""

    def _scalar(self, v: Any, kind: str, where: str) -> Any:
        ok = {"int": isinstance(v, int) and not isinstance(v, bool),
              "float": isinstance(v, (int, float)) and not isinstance(v, bool),
              "bool": isinstance(v, bool),
              "str": isinstance(v, str), "path": isinstance(v, (str, Path)),
              "table": isinstance(v, dict), "any": True}[kind]
        if not ok:
            noun = {"int": "a whole number", "float": "a number", "bool": "true or false",
                    "str": "a string", "path": "a file path (string)", "table": "a table"}[kind]
            raise ConfigError(f"{where} = {v!r} must be {noun}")
        if kind in ("int", "float"):
            if isinstance(v, float) and not math.isfinite(v):
                raise ConfigError(f"{where} = {v!r} must be finite")
            if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
                lo = "-inf" if self.lo is None else f"{self.lo:g}"
                hi = "inf" if self.hi is None else f"{self.hi:g}"
                unit = f" {self.unit}" if self.unit else ""
                why = f" ({self.why})" if self.why else ""
                raise ConfigError(f"{where} = {v!r} is out of range: allowed {lo}..{hi}{unit}"
                                  f"{why}", f"set {where} within {lo}..{hi}")
        return v

    def check(self, v: Any, where: str) -> Any:
        """Return ``v`` if it fits this key, else raise :class:`ConfigError` naming ``where``."""
        if self.kind.startswith("list["):
            inner = self.kind[5:-1]
            if not isinstance(v, (list, tuple)):
                raise ConfigError(f"{where} = {v!r} must be a list")
            if self.length is not None and len(v) != self.length:
                raise ConfigError(f"{where} needs {self.length} values, has {len(v)}")
            for i, x in enumerate(v):
                self._scalar(x, inner, f"{where}[{i}]")
            return v
        return self._scalar(v, self.kind, where)


_DEG6 = Key("list[float]", -360, 360, length=6, unit="°")
_SPEED = Key("float", 1e-6, 3.14, unit="rad/s", why="ur_rtde's moveJ limit is 3.14 rad/s")
_ACCEL = Key("float", 1e-6, 40, unit="rad/s²", why="ur_rtde's moveJ limit is 40 rad/s²")

#: Every known section → key → :class:`Key`. ``[detection]`` takes the fields of
#: :class:`tofprox.method.DetectionParams` (checked by it); ``[sim]`` objects and motion are
#: checked by :mod:`tofprox.simscenario`.
SCHEMA: dict[str, dict[str, Key]] = {
    "robot": {"spec": Key("str"), "connect_timeout_s": Key("float", 0.1, 600, unit="s")},
    "sensor": {"spec": Key("str"), "channel": Key("int", 0, 9, why="0 = reference, 1..9 = zones of the 3x3 map"),
               "period_ms": Key("int", 1, 10000, unit="ms"),
               "kilo_iterations": Key("int", 10, 65535),
               "spad_map": Key("int", 1, 15), "short_range": Key("bool"),
               "first_bin": Key("int", 0, 127), "last_bin": Key("int", 0, 127),
               "channel_mask": Key("int", 1, 1023), "i2c_khz": Key("int", 10, 1000, unit="kHz")},
    "grid": {"joints": Key("list[int]", 1, 6), "start_deg": Key("list[float]", -360, 360),
             "stop_deg": Key("list[float]", -360, 360),
             "step_deg": Key("list[float]", 1e-3, 360, unit="°"), "base_deg": _DEG6},
    "envelope": {"min_deg": _DEG6, "max_deg": _DEG6, "max_speed": _SPEED, "max_accel": _ACCEL},
    "sweep": {"out": Key("path"),
              "n_frames": Key("int", 2, 100000,
                              why="the reference model needs a variance per bin: ≥ 2 frames"),
              "settle_s": Key("float", 0, 60, unit="s"), "speed": _SPEED, "accel": _ACCEL,
              "frame_rate_hz": Key("float", 0.01, 1000, unit="Hz"),
              "position_tol": Key("float", 1e-5, 0.5, unit="rad"),
              "adaptive_budget": Key("int", 4, 100000,
                                     why="poses of an --adaptive sweep, coarse grid included"),
              "channels": Key("list[int]", 0, 9,
                              why="channels recorded per pose: 0 = reference, 1..9 = zones")},
    "model": {"store": Key("path"), "out": Key("path")},
    "live": {"model": Key("path"), "calibration": Key("path"),
             "latency_s": Key("float", 0, 5, unit="s"), "max_frames": Key("int", 1, None),
             "allow_other_sensor": Key("bool"), "foxglove": Key("str"), "record": Key("path"),
             "plot_out": Key("path"), "method": Key("str"), "k_of_n": Key("str"),
             "zones": Key("list[int]", 1, 9, why="zones (channels 1..9) detected and fused")},
    "calibrate": {"n_frames": Key("int", 1, 10000), "settle_s": Key("float", 0, 60, unit="s"),
                  "speed": _SPEED, "accel": _ACCEL, "out": Key("path")},
    "detection": {},  # filled lazily from DetectionParams (see _detection_keys)
    "sim": {"seed": Key("int", 0, None), "power_cycles": Key("int", 0, 1000),
            "objects": Key("list[table]"), "motion": Key("table"), "pose_deg": _DEG6},
    "demo": {"out": Key("path"), "n_frames": Key("int", 2, 10000), "seed": Key("int", 0, None),
             "quick": Key("bool")},
}


def _detection_keys() -> dict[str, Key]:
    import dataclasses

    from tofprox.method import DetectionParams

    return {f.name: Key("any") for f in dataclasses.fields(DetectionParams)}


def _section_keys(name: str) -> dict[str, Key]:
    return _detection_keys() if name == "detection" else SCHEMA[name]


def closest(word: str, known: Iterable[str]) -> str | None:
    """The known name closest to ``word`` (difflib), or None when nothing is close."""
    match = difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    return match[0] if match else None


def check_known(table: dict[str, Any], known: Iterable[str], where: str) -> None:
    """Refuse a key of ``table`` not in ``known``, naming the closest known key.

    Usable by any TOML reader (the evaluation's included): ``where`` is e.g. ``"eval.toml [run]"``.
    """
    known = list(known)
    for key in table:
        if key not in known:
            near = closest(key, known)
            hint = f" (did you mean {near}?)" if near else ""
            raise ConfigError(f"{where}: unknown key {key!r}{hint}",
                              f"known keys: {', '.join(sorted(known))}")


def validate(config: dict[str, Any], source: str = "config") -> dict[str, Any]:
    """Check every section, key, type and range of ``config``; returns it unchanged."""
    for name, table in config.items():
        if name not in SCHEMA:
            near = closest(name, SCHEMA)
            hint = f" (did you mean [{near}]?)" if near else ""
            raise ConfigError(f"{source}: unknown section [{name}]{hint}",
                              f"known sections: {', '.join(f'[{s}]' for s in SCHEMA)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: {name} must be a table ([{name}]), not a value")
        keys = _section_keys(name)
        check_known(table, keys, f"{source} [{name}]")
        for key, value in table.items():
            try:
                keys[key].check(value, f"[{name}].{key}")
            except ConfigError as exc:
                raise ConfigError(f"{source}: {exc.message}", exc.hint) from None
    if "sim" in config:
        from tofprox.simscenario import SimScenario

        try:
            SimScenario.from_config(config["sim"])
        except ConfigError as exc:
            raise ConfigError(f"{source}: {exc.message}", exc.hint) from None
    sensor = config.get("sensor", {})
    if sensor.get("first_bin", 1) > sensor.get("last_bin", 80):
        raise ConfigError(f"{source}: [sensor] first_bin > last_bin",
                          "the paper transfers bins 1..80")
    return config


def preset_names() -> list[str]:
    """Names of the presets shipped in the package (``--config NAME``)."""
    root = resources.files(_PRESET_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def preset_text(name: str) -> str:
    """The TOML text of preset ``name`` (raises :class:`ConfigError` naming the known ones)."""
    name = name[:-5] if name.endswith(".toml") else name
    if name not in preset_names():
        near = closest(name, preset_names())
        raise ConfigError(f"no preset {name!r}" + (f" (did you mean {near}?)" if near else ""),
                          f"presets: {', '.join(preset_names())}")
    return (resources.files(_PRESET_PACKAGE) / f"{name}.toml").read_text(encoding="utf-8")


def load_config(path: str | Path | None) -> dict[str, Any]:
    """Parse and validate a config file or a shipped preset (empty dict for None)."""
    if path is None:
        return {}
    path = Path(path)
    if not path.is_file() and path.parent == Path(".") and path.stem in preset_names():
        text, source = preset_text(path.stem), f"preset {path.stem}"
    else:
        try:
            text, source = path.read_text(encoding="utf-8"), str(path)
        except FileNotFoundError as exc:
            raise ConfigError(f"config file {path} does not exist",
                              f"check the path, or use a preset: --config "
                              f"{'|'.join(preset_names())} ('tofprox presets')") from exc
        except (IsADirectoryError, UnicodeDecodeError) as exc:
            raise ConfigError(f"config file {path} is not a TOML text file ({exc})") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {source} is not valid TOML: {exc}") from exc
    return validate(data, source)


class Settings:
    """Values from flags first, then the config file, then defaults.

    Parameters
    ----------
    args:
        Parsed flags; a flag whose value is None counts as not given.
    config:
        The parsed, validated TOML (:func:`load_config`).
    """

    def __init__(self, args: argparse.Namespace, config: dict[str, Any]) -> None:
        self.args = args
        self.config = config

    def get(self, key: str, default: Any = None, flag: str | None = None,
            required: bool = False) -> Any:
        """The setting ``"section.key"``; ``flag`` is the argparse dest that overrides it.

        A flag value is checked against the same :data:`SCHEMA` rule as the file's.
        """
        section, _, name = key.partition(".")
        if flag is not None and getattr(self.args, flag, None) is not None:
            value = getattr(self.args, flag)
            spec = SCHEMA.get(section, {}).get(name)
            if spec is not None and not isinstance(value, Path):
                try:
                    spec.check(value, f"--{flag.replace('_', '-')}")
                except ConfigError as exc:
                    raise ConfigError(exc.message.replace(" = ", " ", 1), exc.hint) from None
            return value
        node = self.config.get(section, {}).get(name) if name else self.config.get(section)
        if node is not None:
            return node
        if required:
            opt = f" or --{flag.replace('_', '-')}" if flag else ""
            raise ConfigError(f"missing setting {key!r}",
                              f"set {name} in [{section}] of the config file{opt}")
        return default

    def section(self, name: str) -> dict[str, Any]:
        """The table ``[name]`` ({} when absent)."""
        value = self.config.get(name, {})
        if not isinstance(value, dict):
            raise ConfigError(f"config: [{name}] must be a table")
        return value
