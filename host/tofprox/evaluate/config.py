# SPDX-License-Identifier: MIT
"""Evaluation configuration: built-in presets, TOML loading and validation.

A configuration is a nested dict of sections (``run``, ``scene``, ``reference``, ``method`` and
one section per experiment). :data:`FULL` holds the paper's setup; :data:`QUICK` is a set of
overrides that shrinks any configuration so that it runs in well under three minutes.

Layering, lowest first:

1. :data:`FULL` (always the base);
2. the preset named by the file's top-level ``preset`` key (``"full"`` or ``"quick"``);
3. the file's own sections;
4. ``--quick`` on the command line, which applies :data:`QUICK` last and so forces a small run.

Units in the configuration are the ones people measure with: centimetres for object placement,
degrees for the joint grid. :class:`EvalConfig` converts to metres and radians once.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from tofprox._toml import tomllib
from tofprox.errors import ConfigError

__all__ = [
    "FULL",
    "QUICK",
    "PRESETS",
    "EXPERIMENTS",
    "DETECTOR_CHOICES",
    "OBJECT_KINDS",
    "AMBIENT_PRESETS",
    "EvalConfig",
    "load_config",
    "config_from_dict",
]

#: Experiment names in the order they run and appear in the report.
EXPERIMENTS = (
    "self_detection",
    "true_positive",
    "distance",
    "fov",
    "nlos",
    "roc",
    "ablation",
    "ambient",
    "side_by_side",
)

#: Detectors ``tofprox eval`` can score (``[method].detector``, ``--method``): the paper's method,
#: tofprox's own (tofprox.method.make_detector), or both on the same frames. With "both" the
#: paper's eight experiments use the paper's method and ``side_by_side`` scores both.
DETECTOR_CHOICES = ("paper", "tofprox", "both")

#: Object kinds the simulator provides (tofprox.sim.objects); foam strips by width.
OBJECT_KINDS = ("finger", "hand", "foam_1cm", "foam_2cm", "foam_4cm")

#: Ambient light presets of the simulated sensor (sensor-model.md §6.2).
AMBIENT_PRESETS = ("dark", "dim_led", "fluorescent", "halogen")

#: Mount parameters and their plausible ranges (docs/simulator.md "Mount"): position along the
#: forearm x (m, link frame; the elbow housing ends at ≈ −0.06, the wrist column at −0.35),
#: height of the optical centre above the tube (m; the paper: "4 cm from the robot surface"),
#: tilt toward (−) / away from (+) the tube and sideways yaw, degrees.
MOUNT_RANGES: dict[str, tuple[float, float]] = {
    "x_m": (-0.20, -0.06), "height_m": (0.02, 0.06), "tilt_deg": (-8.0, 5.0), "yaw_deg": (0.0, 15.0)}
MOUNT_KEYS = tuple(MOUNT_RANGES)

#: The paper's setup (RA-L 2025, §V-A to §V-H).
FULL: dict[str, Any] = {
    "run": {"seed": 20250914, "chunk": 64},
    "scene": {
        # Joints 1-3 do not change the readings (forearm mount); hold them at a fixed pose.
        "home_deg": [0.0, -90.0, 90.0, -90.0, -90.0, 0.0],
        # The paper's main captures were made under fluorescent light (~500 lux).
        "ambient": "fluorescent",
        # Three-bounce paths via the specular tube: the paper's data contain them (tape lowers
        # but does not remove them, §V-F).
        "three_bounce": True,
        # Tube surface: "taped" (the paper's setup) or "bare" brushed aluminium.
        "finish": "taped",
        # Global factor on three-bounce paths (sensor-model.md §7: 0.1-1).
        "nlos_gain": 0.5,
        # Rays per zone = n_side² (sensor-model default 32).
        "n_side": 32,
        # Objects centred on the zone's footprint along the arm (true) or on the tube's
        # centreline (false: a yawed zone then sees far objects only at its edge).
        "in_footprint": True,
        # Ablation knobs of simulator terms (docs/simulator.md): crosstalk peak "bare" (the
        # measured bare sensor) or "cover" (behind a cover window), zone edge blur in degrees.
        "crosstalk": "bare",
        "zone_blur_deg": 1.5,
        # Zones rendered in the data sets the nine-zone rows read (evaluate.context
        # ZONED_DATASETS): 9 = all zones of the 3x3 map in the same frames (their centre zone is
        # what the one-zone rows and the paper's experiments read), 1 = the centre zone only.
        "zones": 9,
    },
    # The sensor mount: a declared uncertainty (docs/simulator.md "Mount"). The paper says only
    # "on the forearm, FoV aligned with the surface, 4 cm from the robot surface"; position
    # along the forearm, tilt and yaw are read into that with plausible ranges. `nominal` is
    # chosen by the rule in docs/simulator.md; `band` lists the mounts `tofprox eval --band`
    # runs (every headline figure is then reported with its min-max over the band).
    "mount": {
        # Nominal by the rule (full preset, Dec 2026): x -10 cm, yaw 4° (FPR 0/402 on the 15° grid,
        # 9/402 on the 30° grid); yaw 2° is blind to the wrist (0/402 on every grid).
        "nominal": {"x_m": -0.10, "height_m": 0.04, "tilt_deg": -3.54, "yaw_deg": 4.0},
        "band": [
            {"x_m": -0.07, "height_m": 0.04, "tilt_deg": -3.54, "yaw_deg": 2.0},
            {"x_m": -0.07, "height_m": 0.04, "tilt_deg": -3.54, "yaw_deg": 4.0},
            {"x_m": -0.07, "height_m": 0.04, "tilt_deg": -3.54, "yaw_deg": 6.0},
            {"x_m": -0.07, "height_m": 0.03, "tilt_deg": -1.5, "yaw_deg": 4.0},
        ],
    },
    "reference": {
        # q4 in [-pi, -pi/12], q5 in [-5pi/6, 5pi/12], q6 in [-pi/2, 5pi/12], step pi/12.
        "joints": [3, 4, 5],
        "start_deg": [-180.0, -150.0, -90.0],
        "step_deg": [15.0, 15.0, 15.0],
        "count": [12, 16, 12],
        "n_frames": 50,
        "calibration_frames": 50,
    },
    # detector: "paper" | "tofprox" | "both" (see DETECTOR_CHOICES). It is part
    # of the config digest, so a run of one detector is never resumed as another's.
    "method": {"t": 0.001, "c": 4, "interpolation": "kuhn", "detector": "both"},
    "self_detection": {
        "n_poses": 1000,
        "subsample": [1, 2, 3, 4],
        "interpolations": ["kuhn", "nearest"],
    },
    "true_positive": {
        "n_captures": 275,
        "distance_cm": [1.0, 28.0],
        "distance_bin_cm": 3.0,
        # (object, proximity to the arm surface in cm): finger and hand touch the arm, the foam
        # strips are at 0, 1 and 2 cm.
        "conditions": [
            ["finger", 0.0], ["hand", 0.0],
            ["foam_1cm", 0.0], ["foam_1cm", 1.0], ["foam_1cm", 2.0],
            ["foam_2cm", 0.0], ["foam_2cm", 1.0], ["foam_2cm", 2.0],
            ["foam_4cm", 0.0], ["foam_4cm", 1.0], ["foam_4cm", 2.0],
        ],
    },
    "distance": {"baseline_blind_spot_cm": 5.0},
    "fov": {
        "objects": ["foam_4cm", "foam_2cm"],
        "distances_cm": [2.0, 5.0, 8.0, 11.0, 14.0, 17.0, 20.0, 23.0, 26.0],
        "proximities_cm": [0.0, 2.0, 4.0, 6.0, 8.0],
        "repeats": 5,
    },
    "nlos": {
        # The paper covers the arm in masking tape for every experiment, NLOS included (§V-G);
        # "bare" runs it on the specular aluminium tube, with its own reference sweep.
        "finish": "taped",
        "proximities_cm": [6.0, 8.0],
        "t_values": [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1],
    },
    "roc": {
        "t_values": [1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 3e-2, 1e-1, 3e-1],
        "c_values": [1, 2, 3, 4, 5, 6, 8, 10, 12],
    },
    "ablation": {"conditions": ["base", "no_preprocessing", "no_calibration", "no_trimming"]},
    "ambient": {
        "reference_lighting": "dim_led",
        "lightings": ["dark", "dim_led", "fluorescent", "halogen"],
        # The paper's FPRs are multiples of 1/101.
        "n_poses": 101,
        # Reference grid subsampling for the new reference (1 = the same grid as the main one).
        "reference_subsample": 1,
    },
    # The paper's method and tofprox's detector on the same frames, each at its own operating
    # point matched on robot-only captures (FPR <= 0.002). Temporal rows: `sequence_poses` still
    # poses (taken from the robot-only and the object captures) rendered `sequence_frames` times;
    # coarse rows: the reference grid sub-sampled by `coarse_subsample` (15° -> 30°); adaptive
    # rows: an adaptive sweep of `adaptive_budget` of the grid's poses (0: no adaptive rows).
    "side_by_side": {"sequence_poses": 200, "sequence_frames": 8, "coarse_subsample": 2,
                     "adaptive_budget": 230},
    "experiments": {"run": list(EXPERIMENTS)},
}

#: Overrides that make any configuration small enough for CI (< 3 min on 2 cores).
QUICK: dict[str, Any] = {
    "scene": {"n_side": 16},
    "reference": {"start_deg": [-180.0, -150.0, -90.0], "step_deg": [30.0, 30.0, 30.0],
                  "count": [6, 8, 6], "n_frames": 12, "calibration_frames": 20},
    "self_detection": {"n_poses": 200, "subsample": [1, 2]},
    "true_positive": {"n_captures": 110},
    "fov": {"distances_cm": [3.0, 10.0, 17.0, 24.0], "repeats": 2},
    "ambient": {"n_poses": 40, "reference_subsample": 1},
    "side_by_side": {"sequence_poses": 30, "adaptive_budget": 60},
}

PRESETS: dict[str, dict[str, Any]] = {"full": {}, "quick": QUICK}


def _merge(base: dict[str, Any], over: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """Deep-merge ``over`` into a copy of ``base``; unknown keys are configuration errors."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        name = f"{where}{key}"
        if key not in out:
            known = ", ".join(sorted(out))
            raise ConfigError(f"unknown configuration key '{name}'",
                              f"use one of: {known} (see configs/eval.toml)")
        if isinstance(out[key], dict):
            if not isinstance(value, Mapping):
                raise ConfigError(f"'{name}' must be a table, got {type(value).__name__}",
                                  f"write it as [{name}] with keys {', '.join(sorted(out[key]))}")
            out[key] = _merge(out[key], value, f"{name}.")
        else:
            out[key] = copy.deepcopy(value)
    return out


def _num(d: Mapping[str, Any], key: str, where: str, lo: float | None = None,
         hi: float | None = None, integer: bool = False, lo_open: bool = False) -> float:
    value = d[key]
    ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type:
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"'{where}.{key}' must be {kind}, got {value!r}",
                          f"write {kind} for '{where}.{key}' (see configs/eval.toml)")
    below = lo is not None and (value <= lo if lo_open else value < lo)
    if below or (hi is not None and value > hi) or value != value:
        bracket = "(" if lo_open else "["
        raise ConfigError(f"'{where}.{key}' = {value!r} is out of range",
                          f"use a value in {bracket}{lo}, {hi}]")
    return value


def _num_list(d: Mapping[str, Any], key: str, where: str, length: int | None = None,
              lo: float | None = None, hi: float | None = None,
              integer: bool = False, lo_open: bool = False) -> list:
    values = d[key]
    if not isinstance(values, list) or not values:
        raise ConfigError(f"'{where}.{key}' must be a non-empty list, got {values!r}",
                          f"write '{where}.{key}' as a TOML array, e.g. [1, 2]")
    if length is not None and len(values) != length:
        raise ConfigError(f"'{where}.{key}' must have {length} entries, got {len(values)}",
                          f"give one entry per sampled joint ({length} values)")
    tmp = {key: None}
    for v in values:
        tmp[key] = v
        _num(tmp, key, where, lo, hi, integer, lo_open)
    return list(values)


def _choice(value: Any, allowed: tuple[str, ...], name: str) -> str:
    if value not in allowed:
        raise ConfigError(f"'{name}' = {value!r} is not known", f"use one of: {', '.join(allowed)}")
    return value


def _validate(cfg: dict[str, Any]) -> None:
    run = cfg["run"]
    _num(run, "seed", "run", 0, integer=True)
    _num(run, "chunk", "run", 1, 100000, integer=True)
    scene = cfg["scene"]
    _num_list(scene, "home_deg", "scene", 6, -360, 360)
    _choice(scene["ambient"], AMBIENT_PRESETS, "scene.ambient")
    if not isinstance(scene["three_bounce"], bool):
        raise ConfigError("'scene.three_bounce' must be true or false",
                          "write three_bounce = true or three_bounce = false")
    _choice(scene["finish"], ("taped", "bare"), "scene.finish")
    _num(scene, "nlos_gain", "scene", 0, 10)
    _num(scene, "n_side", "scene", 2, 128, integer=True)
    _choice(scene["crosstalk"], ("bare", "cover"), "scene.crosstalk")
    _num(scene, "zone_blur_deg", "scene", 0, 5)
    if scene["zones"] not in (1, 9) or isinstance(scene["zones"], bool):
        raise ConfigError(f"'scene.zones' = {scene['zones']!r} is not 1 or 9",
                          "write zones = 9 (all zones of the 3x3 map) or zones = 1 (centre zone only)")
    if not isinstance(scene["in_footprint"], bool):
        raise ConfigError("'scene.in_footprint' must be true or false", "write in_footprint = true")
    ref = cfg["reference"]
    joints = _num_list(ref, "joints", "reference", None, 0, 5, integer=True)
    n = len(joints)
    if len(set(joints)) != n:
        raise ConfigError(f"'reference.joints' has repeated joints: {joints}",
                          "list each sampled joint once, e.g. [4, 5, 6]")
    _num_list(ref, "start_deg", "reference", n, -360, 360)
    _num_list(ref, "step_deg", "reference", n, 0.01, 360)
    _num_list(ref, "count", "reference", n, 2, 1000, integer=True)
    _num(ref, "n_frames", "reference", 2, 10000, integer=True)
    _num(ref, "calibration_frames", "reference", 1, 10000, integer=True)
    mount = cfg["mount"]
    for i, entry in enumerate([mount["nominal"]] + list(mount["band"])):
        where = "mount.nominal" if i == 0 else f"mount.band[{i - 1}]"
        if not isinstance(entry, dict) or set(entry) != set(MOUNT_KEYS):
            raise ConfigError(f"'{where}' must set exactly {', '.join(MOUNT_KEYS)}",
                              'e.g. {x_m = -0.07, height_m = 0.04, tilt_deg = -3.54, yaw_deg = 4.0}')
        for key, (lo, hi) in MOUNT_RANGES.items():
            _num(entry, key, where, lo, hi)
    m = cfg["method"]
    _num(m, "t", "method", 0, 1, lo_open=True)
    _num(m, "c", "method", 1, 128, integer=True)
    _choice(m["interpolation"], ("kuhn", "delaunay", "nearest"), "method.interpolation")
    _choice(m["detector"], DETECTOR_CHOICES, "method.detector")
    sbs = cfg["side_by_side"]
    _num(sbs, "sequence_poses", "side_by_side", 1, 10**5, integer=True)
    _num(sbs, "sequence_frames", "side_by_side", 1, 64, integer=True)
    _num(sbs, "coarse_subsample", "side_by_side", 1, 12, integer=True)
    _num(sbs, "adaptive_budget", "side_by_side", 0, 10**6, integer=True)
    sd = cfg["self_detection"]
    _num(sd, "n_poses", "self_detection", 1, 10**6, integer=True)
    subs = _num_list(sd, "subsample", "self_detection", None, 1, 100, integer=True)
    if 1 not in subs:
        raise ConfigError("'self_detection.subsample' must include 1 (the full grid)",
                          "the full-density model is the one the other experiments use")
    for k in subs:
        if any((c - 1) // k < 1 for c in ref["count"]):
            raise ConfigError(f"'self_detection.subsample' factor {k} leaves fewer than 2 grid "
                              f"values on some joint of {ref['count']}",
                              "use smaller factors or a larger reference grid")
    if not isinstance(sd["interpolations"], list) or not sd["interpolations"]:
        raise ConfigError("'self_detection.interpolations' must be a non-empty list",
                          'use e.g. interpolations = ["kuhn", "nearest"]')
    for i in sd["interpolations"]:
        _choice(i, ("kuhn", "delaunay", "nearest"), "self_detection.interpolations")
    tp = cfg["true_positive"]
    _num(tp, "n_captures", "true_positive", 1, 10**6, integer=True)
    lo, hi = _num_list(tp, "distance_cm", "true_positive", 2, 0.1, 90)
    if lo >= hi:
        raise ConfigError(f"'true_positive.distance_cm' = {[lo, hi]} must be [low, high], low < high",
                          "write the range low first, e.g. distance_cm = [1.0, 28.0]")
    _num(tp, "distance_bin_cm", "true_positive", 0.1, 90)
    conds = tp["conditions"]
    if not isinstance(conds, list) or not conds:
        raise ConfigError("'true_positive.conditions' must be a non-empty list of [object, cm]",
                          'use e.g. conditions = [["finger", 0.0], ["foam_4cm", 1.0]]')
    for c in conds:
        if not (isinstance(c, list) and len(c) == 2):
            raise ConfigError(f"'true_positive.conditions' entry {c!r} must be [object, proximity_cm]",
                              'write each entry as ["object", proximity_cm], e.g. ["foam_2cm", 1.0]')
        _choice(c[0], OBJECT_KINDS, "true_positive.conditions object")
        _num({"p": c[1]}, "p", "true_positive.conditions proximity_cm", 0, 20)
    _num(cfg["distance"], "baseline_blind_spot_cm", "distance", 0, 90)
    fov = cfg["fov"]
    for o in fov["objects"]:
        _choice(o, OBJECT_KINDS, "fov.objects")
    _num_list(fov, "distances_cm", "fov", None, 0.1, 90)
    _num_list(fov, "proximities_cm", "fov", None, 0, 20)
    _num(fov, "repeats", "fov", 1, 10000, integer=True)
    nl = cfg["nlos"]
    _choice(nl["finish"], ("taped", "bare"), "nlos.finish")
    _num_list(nl, "proximities_cm", "nlos", None, 0, 20)
    _num_list(nl, "t_values", "nlos", None, 0, 1, lo_open=True)
    missing = [p for p in nl["proximities_cm"] if p not in fov["proximities_cm"]]
    if missing:
        raise ConfigError(f"'nlos.proximities_cm' {missing} are not in 'fov.proximities_cm'",
                          "the NLOS objects are the field-of-view captures at those proximities "
                          "(paper §V-G); add them to fov.proximities_cm")
    roc = cfg["roc"]
    _num_list(roc, "t_values", "roc", None, 0, 1, lo_open=True)
    _num_list(roc, "c_values", "roc", None, 1, 128, integer=True)
    for a in cfg["ablation"]["conditions"]:
        _choice(a, ("base", "no_preprocessing", "no_calibration", "no_trimming"),
                "ablation.conditions")
    amb = cfg["ambient"]
    _choice(amb["reference_lighting"], AMBIENT_PRESETS, "ambient.reference_lighting")
    for a in amb["lightings"]:
        _choice(a, AMBIENT_PRESETS, "ambient.lightings")
    _num(amb, "n_poses", "ambient", 1, 10**6, integer=True)
    _num(amb, "reference_subsample", "ambient", 1, 100, integer=True)
    for e in cfg["experiments"]["run"]:
        _choice(e, EXPERIMENTS, "experiments.run")


@dataclass(frozen=True)
class EvalConfig:
    """A validated evaluation configuration.

    Attributes
    ----------
    data:
        The merged, validated configuration dict (config units: cm, degrees).
    preset:
        Name of the preset the configuration was built from ("full", "quick", or
        "quick (forced)" when ``--quick`` was given).
    source:
        Path of the TOML file, or ``"<dict>"``.
    """

    data: dict[str, Any]
    preset: str
    source: str

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self.data[section]

    @property
    def seed(self) -> int:
        """The master seed of the run."""
        return int(self.data["run"]["seed"])

    def digest(self, *sections: str) -> str:
        """A short stable hash of the given sections (all when none given), for cache keys."""
        part = {s: self.data[s] for s in (sections or sorted(self.data))}
        blob = json.dumps(part, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def mount(self) -> dict[str, float]:
        """The nominal mount (x_m, height_m, tilt_deg, yaw_deg)."""
        return dict(self.data["mount"]["nominal"])

    def with_mount(self, mount: Mapping[str, float]) -> "EvalConfig":
        """The same configuration with another nominal mount (one member of the band)."""
        data = json.loads(json.dumps(self.data))
        data["mount"]["nominal"] = dict(mount)
        _validate(data)
        return EvalConfig(data=data, preset=self.preset, source=self.source)

    def with_detector(self, detector: str) -> "EvalConfig":
        """The same configuration scored by another detector ("paper", "tofprox" or "both")."""
        data = json.loads(json.dumps(self.data))
        data["method"]["detector"] = detector
        try:
            _validate(data)
        except ConfigError as exc:
            raise ConfigError(f"--method: {exc.message}", exc.hint) from None
        return EvalConfig(data=data, preset=self.preset, source=self.source)

    def methods(self) -> tuple[str, ...]:
        """The detectors scored side by side: ("paper", "tofprox") for "both", else one."""
        d = self.data["method"]["detector"]
        return ("paper", "tofprox") if d == "both" else (d,)

    def home_rad(self) -> list[float]:
        """The fixed joint pose (rad) used for the joints not in the reference grid."""
        return [math.radians(v) for v in self.data["scene"]["home_deg"]]

    def grid_rad(self) -> dict[str, list]:
        """The reference grid in the capture-store form: joints, start (rad), step (rad), count."""
        ref = self.data["reference"]
        return {
            "joints": list(ref["joints"]),
            "start": [math.radians(v) for v in ref["start_deg"]],
            "step": [math.radians(v) for v in ref["step_deg"]],
            "count": list(ref["count"]),
        }


def config_from_dict(raw: Mapping[str, Any], source: str = "<dict>",
                     force_quick: bool = False) -> EvalConfig:
    """Build and validate a configuration from a TOML-shaped dict.

    Parameters
    ----------
    raw:
        Top-level ``preset`` key (optional) and sections overriding the preset.
    source:
        Where ``raw`` came from, for error messages.
    force_quick:
        Apply :data:`QUICK` after everything else (the ``--quick`` flag).

    Raises
    ------
    ConfigError
        On unknown keys, wrong types or values out of range; the message names the key.
    """
    raw = dict(raw)
    preset = raw.pop("preset", "full")
    if preset not in PRESETS:
        raise ConfigError(f"{source}: preset = {preset!r} is not known",
                          f"use one of: {', '.join(PRESETS)}")
    try:
        cfg = _merge(FULL, PRESETS[preset])
        cfg = _merge(cfg, raw)
        if force_quick:
            cfg = _merge(cfg, QUICK)
            preset = "quick (forced)"
        _validate(cfg)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc.message}", exc.hint) from None
    return EvalConfig(data=cfg, preset=preset, source=source)


def load_config(path: str | Path, force_quick: bool = False) -> EvalConfig:
    """Load and validate an evaluation configuration file (TOML).

    Raises
    ------
    ConfigError
        If the file is missing, is not valid TOML, or holds an invalid configuration.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"configuration file {path} does not exist",
                          "pass --config configs/eval.toml or configs/eval-quick.toml") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path} is not valid TOML: {exc}", "fix the syntax at that line") from None
    return config_from_dict(raw, source=str(path), force_quick=force_quick)
