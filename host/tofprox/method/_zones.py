# SPDX-License-Identifier: MIT
"""All nine zones: one detector per zone, detections fused into the closest object and its zone.

Every zone has its own reference model (built from the same sweep's frames of that zone's
channel, :meth:`ReferenceModel.from_store` with ``channel=``); a frame of all zones is detected
zone by zone and the nearest detection wins. Zones whose model is missing are not watched.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tofprox.errors import ConfigError
from tofprox.method._results import Detection, DetectionBatch
from tofprox.zones import N_ZONES

__all__ = ["ZoneFusion", "FusedDetection", "FusedBatch", "N_ZONES"]



@dataclass(frozen=True)
class FusedDetection:
    """One frame of all zones.

    Attributes
    ----------
    distance_m : closest object over the zones, m (None: nothing detected).
    zone : 0-based zone of that object (None: nothing detected).
    per_zone : {zone: Detection}.
    """

    distance_m: float | None
    zone: int | None
    per_zone: dict[int, Detection]

    @property
    def detected(self) -> bool:
        return self.distance_m is not None


@dataclass(frozen=True)
class FusedBatch:
    """N frames of all zones: ``distance_m`` (N,) NaN = none, ``zone`` (N,) -1 = none,
    ``per_zone`` {zone: DetectionBatch}."""

    distance_m: np.ndarray
    zone: np.ndarray
    per_zone: dict[int, DetectionBatch]

    @property
    def detected(self) -> np.ndarray:
        return ~np.isnan(self.distance_m)


class ZoneFusion:
    """Detect in several zones at once.

    Parameters
    ----------
    detectors : {zone (0..8): detector} - any detector with ``detect(hist, q)`` (paper or tofprox).
    """

    def __init__(self, detectors: dict[int, object]) -> None:
        if not detectors:
            raise ConfigError("zone fusion needs at least one zone's detector")
        bad = [z for z in detectors if not (isinstance(z, int) and 0 <= z < N_ZONES)]
        if bad:
            raise ConfigError(f"zones must be 0..{N_ZONES - 1}, got {bad}")
        self.detectors = dict(sorted(detectors.items()))

    def detect(self, hists, q, boot_counter: int | None = None):
        """``hists`` (9, 128) for one frame or (N, 9, 128) for a batch, indexed by zone; q as
        for a single detector. Returns :class:`FusedDetection` or :class:`FusedBatch`."""
        H = np.asarray(hists)
        if H.ndim not in (2, 3) or H.shape[-2] != N_ZONES:
            raise ConfigError(f"zone fusion needs ({N_ZONES}, 128) or (N, {N_ZONES}, 128) histograms, "
                              f"got {H.shape}", "pass every zone's histogram, zone z at index z")
        if H.ndim == 2:
            per = {z: det.detect(H[z], q, boot_counter) for z, det in self.detectors.items()}
            hits = [(d.distance_m, z) for z, d in per.items() if d.distance_m is not None]
            dist, zone = min(hits) if hits else (None, None)
            return FusedDetection(dist, zone, per)
        per = {z: det.detect(H[:, z], q, boot_counter) for z, det in self.detectors.items()}
        zones = np.array(list(per))
        D = np.stack([per[z].distance_m for z in zones], axis=1)         # (N, Z)
        D_filled = np.where(np.isnan(D), np.inf, D)
        k = np.argmin(D_filled, axis=1)
        best = D_filled[np.arange(len(D)), k]
        found = np.isfinite(best)
        return FusedBatch(np.where(found, best, np.nan), np.where(found, zones[k], -1), per)
