# SPDX-License-Identifier: MIT
"""The UW graphics group's TMF8820 capture JSON (LCSPCData, SPAD-ICCP-Summer-School).

A file is a JSON list of records, one capture each, with ``hists`` (9 zones × 128 bins,
channel i + 1 of the sensor is ``hists[i]``), ``reference_hist`` (128 bins, channel 0),
``distances`` (one dict of on-chip results: ``depths_1``/``depths_2`` in mm,
``confs_1``/``confs_2``), ``pose`` (4×4, sensor looks along +z), ``joint_angles`` (6, rad)
and, for the planar set, ``dist_to_plane`` (m).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tofprox.errors import ConfigError

__all__ = ["UWCaptures", "load_uw_json", "shared_external_dir", "PLANAR_SET"]

#: Path of the planar-target set, relative to the shared external folder.
PLANAR_SET = "SPAD-ICCP-Summer-School/part_2_active_SPADs/data/distance_data.json"


@dataclass(frozen=True)
class UWCaptures:
    """Captures from one UW JSON file, as arrays.

    Attributes
    ----------
    zones:
        ``(N, 9, 128)`` int64 photon counts; zone index z is sensor channel z + 1.
    reference:
        ``(N, 128)`` int64 counts of the reference channel (channel 0).
    onchip_depth_mm:
        ``(N, 2, 9)`` on-chip distances in mm (object 1, object 2), 0 = none.
    onchip_confidence:
        ``(N, 2, 9)`` on-chip confidences 0..255.
    pose:
        ``(N, 4, 4)`` sensor pose (sensor looks along +z).
    joint_angles:
        ``(N, 6)`` rad.
    ground_truth_m:
        ``(N,)`` distance to the plane in m, or None if the file has none.
    """

    zones: np.ndarray
    reference: np.ndarray
    onchip_depth_mm: np.ndarray
    onchip_confidence: np.ndarray
    pose: np.ndarray
    joint_angles: np.ndarray
    ground_truth_m: np.ndarray | None

    def __len__(self) -> int:
        return len(self.zones)

    def channels(self) -> np.ndarray:
        """All 10 channels as ``(N, 10, 128)``: channel 0 = reference, 1..9 = zones."""
        return np.concatenate([self.reference[:, None, :], self.zones], axis=1)


def shared_external_dir(repo_root: Path | None = None) -> Path:
    """The shared real-data folder, ``../shared/external`` beside the repository checkout."""
    root = repo_root or Path(__file__).resolve().parents[3]
    return root.parent / "shared" / "external"


def load_uw_json(path: str | Path) -> UWCaptures:
    """Read a UW capture JSON file.

    Raises
    ------
    ConfigError
        If the file is missing or a record lacks a field or has the wrong shape.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no UW capture file at {path}",
                          "pass the path of a JSON list of captures (e.g. LCSPCData real/*/*.json)")
    with path.open() as fh:
        try:
            records = json.load(fh)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{path}: not valid JSON ({exc})",
                              "pass a UW capture file: a JSON list of capture records") from exc
    if not isinstance(records, list) or not records:
        raise ConfigError(f"{path}: expected a non-empty JSON list of capture records")
    try:
        zones = np.array([r["hists"] for r in records], dtype=np.int64)
        reference = np.array([r["reference_hist"] for r in records], dtype=np.int64)
        onchip = [r["distances"][0] if r.get("distances") else {} for r in records]
        depth = np.array([[o.get("depths_1", [0] * 9), o.get("depths_2", [0] * 9)] for o in onchip],
                         dtype=np.float64)
        conf = np.array([[o.get("confs_1", [0] * 9), o.get("confs_2", [0] * 9)] for o in onchip],
                        dtype=np.float64)
        pose = np.array([r["pose"] for r in records], dtype=np.float64)
        joints = np.array([r["joint_angles"] for r in records], dtype=np.float64)
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        raise ConfigError(f"{path}: not in the UW capture format ({exc})") from exc
    if zones.shape[1:] != (9, 128) or reference.shape[1:] != (128,):
        raise ConfigError(f"{path}: expected hists of shape (9, 128) and reference_hist of 128 bins, "
                          f"got {zones.shape[1:]} and {reference.shape[1:]}")
    truth = None
    if all("dist_to_plane" in r for r in records):
        truth = np.array([r["dist_to_plane"] for r in records], dtype=np.float64)
    return UWCaptures(zones, reference, depth, conf, pose, joints, truth)
