# SPDX-License-Identifier: MIT
"""Every zone of a :class:`~tofprox.evaluate.context.Context`: one reference model and one
calibration per zone from the setup's one sweep and calibration frames, and detection fused
over the zones.

The reference sweep and the calibration frames of a setup are rendered once with all nine
zones (``[scene].zones`` = 9, :data:`~tofprox.evaluate.context.ZONED_DATASETS`); zone z's model
is built from zone z's channel of those frames, exactly as the centre zone's (which is
:meth:`Context.model` itself) — the same power-up protocol (sweep on the reference power-up,
calibration frames at J_1 after the power cycle).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from tqdm import tqdm

from tofprox.evaluate import bridge
from tofprox.evaluate.scenarios import grid_poses

__all__ = ["ZoneMixin"]


def _build_job(q: np.ndarray, frames: np.ndarray, grid: dict, boot_counter: int, path: str) -> None:
    """One zone's reference model built and saved in a worker process."""
    from pathlib import Path

    bridge.save_model(bridge.build_model(q, frames, grid, preprocess=True, boot_counter=boot_counter),
                      Path(path))


class ZoneMixin:
    """Zone models, calibrations and fused detection (mixed into Context, whose caches,
    store, worker pool and single-zone methods it uses)."""

    def zone_models(self, subsample: int = 1, which: str = "main") -> dict[int, Any]:
        """One reference model per zone ``{zone: model}`` from the setup's one sweep (the same
        frames, that zone's channel), preprocessed, sub-sampled as :meth:`model`. Zone 4 is
        :meth:`model` itself. Built in the worker processes when there are several."""
        setup = self._setup(which)
        if (setup.name, 1) not in self._zone_models:
            paths = {z: self.store.model_path(f"{setup.name}-p1-z{z}")
                     for z in range(bridge.N_ZONES) if z != bridge.CENTRE_ZONE}
            missing = [z for z, p in paths.items() if not p.exists()]
            if missing:
                frames = self._sweep(setup)["zones"]
                jobs = [(grid_poses(self.cfg), np.ascontiguousarray(frames[:, :, z]), self.cfg.grid_rad(),
                         setup.power_ups[0], str(paths[z])) for z in missing]
                bar = tqdm(total=len(jobs), desc=f"zone models {setup.name}", unit="zone",
                           disable=not self.progress, leave=False)
                if self.workers > 1:
                    if self._pool is None:
                        self._pool = ProcessPoolExecutor(max_workers=self.workers)
                    for f in [self._pool.submit(_build_job, *job) for job in jobs]:
                        f.result()
                        bar.update(1)
                else:
                    for job in jobs:
                        _build_job(*job)
                        bar.update(1)
                bar.close()
            models = {z: bridge.load_model(p) for z, p in paths.items()}
            models[bridge.CENTRE_ZONE] = self.model(which=which)
            self._zone_models[(setup.name, 1)] = dict(sorted(models.items()))
        key = (setup.name, subsample)
        if key not in self._zone_models:
            self._zone_models[key] = {z: bridge.subsample_model(m, subsample)
                                      for z, m in self._zone_models[(setup.name, 1)].items()}
        return self._zone_models[key]

    def zone_calibrations(self, which: str = "main") -> dict[int, Any]:
        """One calibration per zone ``{zone: Calibration}`` from the same calibration frames
        (zone 4 is :meth:`calibration`)."""
        setup = self._setup(which)
        if setup.name not in self._zone_calibrations:
            frames = self._calibration_frames(setup)["zones"][0]
            models = self.zone_models(which=which)
            cal = {z: bridge.calibrate(m, frames[:, z], setup.power_ups[1]) for z, m in models.items()
                   if z != bridge.CENTRE_ZONE}
            cal[bridge.CENTRE_ZONE] = self.calibration(which)
            self._zone_calibrations[setup.name] = dict(sorted(cal.items()))
        return self._zone_calibrations[setup.name]

    def detect_zones(self, caps: Any, subsample: int = 1, which: str = "main",
                     detector: str | None = None, **params: Any) -> dict[str, np.ndarray]:
        """Every zone detected with its own model and calibration at the same parameters, fused
        into the closest object and its zone (:func:`bridge.detect_zones`, which lists the
        returned arrays). ``caps`` must hold every zone (a :data:`ZONED_DATASETS` data set with
        ``[scene].zones`` = 9)."""
        if caps.zones is None:
            raise ValueError("these captures hold the centre zone only; nine-zone rows need "
                             "[scene].zones = 9 and a data set of ZONED_DATASETS")
        return bridge.detect_zones(self.zone_models(subsample, which), self.zone_calibrations(which),
                                   caps.zones, caps.scen.q, self._params(params),
                                   detector=detector or self.detector(), cache=self.detectors)

    def zone_margins(self, caps: Any, c_values: list[int], subsample: int = 1, which: str = "main",
                     detector: str | None = None) -> np.ndarray:
        """Decision margins of :meth:`detect_zones`: the smallest over the zones (the fused row
        detects when any zone does)."""
        models, calibs = self.zone_models(subsample, which), self.zone_calibrations(which)
        full = self._params({})
        return np.minimum.reduce([
            bridge.margins(models[z], calibs[z], caps.zones[:, z], caps.scen.q, full, c_values,
                           detector=detector or self.detector(), cache=self.detectors)
            for z in models])
