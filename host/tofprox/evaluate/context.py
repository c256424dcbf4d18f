# SPDX-License-Identifier: MIT
"""Shared state of one evaluation run: rendered data sets, reference models, calibrations.

Experiments ask the :class:`Context` for what they need; it renders (through
:mod:`tofprox.evaluate.bridge`, the only module that talks to the simulator and the method),
caches in the output directory, and hands back arrays. Everything is created lazily, so a
resumed run that only has to redo the report renders nothing.

Power-up protocol (paper §IV-D): the reference sweep is captured on one power-up of the
sensor; the sensor is then power-cycled, the calibration frames are captured at J_1 and every
test capture is made on that second power-up. The "no calibration" ablation uses the same test
captures with calibration switched off. The ambient-light experiment repeats this with its own
reference (power-ups 2 and 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm import tqdm

from tofprox.evaluate import bridge
from tofprox.evaluate.config import EvalConfig
from tofprox.evaluate.scenarios import (
    Scenarios,
    fov_captures,
    grid_poses,
    robot_only,
    stream_rng,
    tpr_captures,
)
from tofprox.evaluate.store import OutputStore

__all__ = ["Context", "Captures", "MAIN", "AMBIENT"]

#: Power-ups (reference, test) of the main experiments and of the ambient experiment.
MAIN = (0, 1)
AMBIENT = (2, 3)


@dataclass(frozen=True)
class Captures:
    """Rendered single-frame captures of a :class:`Scenarios` table.

    Attributes
    ----------
    scen:
        What was rendered.
    counts:
        ``(N, 128)`` photon counts (one noisy frame per capture).
    truth_m:
        Ground-truth distance from the sensor to the object's closest point, m (NaN: no object).
    onchip_m:
        ``(N, 2)`` the sensor's own two distance estimates for the zone, m (NaN: not reported).
    """

    scen: Scenarios
    counts: np.ndarray
    truth_m: np.ndarray
    onchip_m: np.ndarray


class Context:
    """Lazily rendered, cached inputs of the experiments.

    Parameters
    ----------
    cfg:
        The configuration.
    store:
        The output directory.
    progress:
        Show tqdm progress bars.
    """

    def __init__(self, cfg: EvalConfig, store: OutputStore, progress: bool = True) -> None:
        self.cfg = cfg
        self.store = store
        self.progress = progress
        self._captures: dict[str, Captures] = {}
        self._models: dict[tuple, Any] = {}
        self._calibrations: dict[tuple, Any] = {}
        self._sweeps: dict[str, np.ndarray] = {}
        self.sim = bridge.SimBackend(cfg)

    # -- rendering ----------------------------------------------------------------------------

    def _render_chunked(self, name: str, q: np.ndarray, scen: Scenarios | None, *,
                        lighting: str, power_up: int, three_bounce: bool,
                        n_frames: int) -> dict[str, np.ndarray]:
        """Render rows in chunks, reusing chunks already in the cache; concatenates the chunks."""
        size = self.cfg["run"]["chunk"]
        n = len(q)
        n_chunks = max(1, math.ceil(n / size))
        parts: list[dict[str, np.ndarray]] = []
        bar = tqdm(total=n, desc=f"render {name}", unit="capture", disable=not self.progress,
                   leave=False)
        for i in range(n_chunks):
            rows = slice(i * size, min(n, (i + 1) * size))
            part = self.store.load_chunk(name, i)
            if part is None:
                rng = stream_rng(self.cfg.seed, "render", name, i)
                sub = scen.subset(np.arange(n)[rows]) if scen is not None else None
                part = self.sim.render(q[rows], sub, lighting=lighting, power_up=power_up,
                                       three_bounce=three_bounce, n_frames=n_frames, rng=rng)
                self.store.save_chunk(name, i, part)
            parts.append(part)
            bar.update(rows.stop - rows.start)
        bar.close()
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def captures(self, name: str) -> Captures:
        """A test data set by name (see :meth:`_scenarios_for`)."""
        if name not in self._captures:
            scen, lighting, power_up, three_bounce = self._scenarios_for(name)
            out = self._render_chunked(name, scen.q, scen, lighting=lighting, power_up=power_up,
                                       three_bounce=three_bounce, n_frames=1)
            self._captures[name] = Captures(scen, out["counts"][:, 0, :], out["truth_m"],
                                            out["onchip_m"])
        return self._captures[name]

    def _scenarios_for(self, name: str) -> tuple[Scenarios, str, int, bool]:
        cfg = self.cfg
        light = cfg["scene"]["ambient"]
        tb = cfg["scene"]["three_bounce"]
        test = MAIN[1]
        if name == "robot_only":
            return robot_only(cfg, cfg["self_detection"]["n_poses"], "robot_only"), light, test, tb
        if name == "tpr":
            return tpr_captures(cfg), light, test, tb
        if name == "fov":
            return fov_captures(cfg), light, test, tb
        if name == "nlos_other_bounce":
            fov = fov_captures(cfg)
            keep = np.isin(np.round(fov.proximity_m * 100, 6), cfg["nlos"]["proximities_cm"])
            return fov.subset(keep), light, test, not tb
        if name.startswith("ambient_"):
            lighting = name.removeprefix("ambient_")
            n = cfg["ambient"]["n_poses"]
            return robot_only(cfg, n, "ambient_poses"), lighting, AMBIENT[1], tb
        raise KeyError(f"no data set named {name!r}")

    # -- reference models and calibration -----------------------------------------------------

    def _sweep(self, which: str) -> np.ndarray:
        """Reference sweep frames ``(P, F, 128)`` on the full grid (``which``: main/ambient)."""
        if which not in self._sweeps:
            cfg = self.cfg
            q = grid_poses(cfg)
            lighting = cfg["scene"]["ambient"] if which == "main" else \
                cfg["ambient"]["reference_lighting"]
            power_up = MAIN[0] if which == "main" else AMBIENT[0]
            out = self._render_chunked(f"reference_{which}", q, None, lighting=lighting,
                                       power_up=power_up, three_bounce=cfg["scene"]["three_bounce"],
                                       n_frames=cfg["reference"]["n_frames"])
            self._sweeps[which] = out["counts"]
        return self._sweeps[which]

    def model(self, interpolation: str | None = None, subsample: int = 1,
              preprocess: bool = True, which: str = "main") -> Any:
        """A reference model built from the (sub-sampled) sweep, cached in the output directory."""
        interpolation = interpolation or self.cfg["method"]["interpolation"]
        key = (which, interpolation, subsample, preprocess)
        if key not in self._models:
            path = self.store.model_path(f"{which}-{interpolation}-s{subsample}-p{int(preprocess)}")
            if path.exists():
                model = bridge.load_model(path)
            else:
                q = grid_poses(self.cfg)
                counts = np.asarray(self.cfg["reference"]["count"])
                frames = self._sweep(which)
                idx = np.arange(len(q)).reshape(counts)
                idx = idx[tuple(slice(None, None, subsample) for _ in counts)].ravel()
                grid = self.cfg.grid_rad()
                grid["step"] = [s * subsample for s in grid["step"]]
                grid["count"] = [len(range(0, c, subsample)) for c in grid["count"]]
                model = bridge.build_model(q[idx], frames[idx], grid, interpolation=interpolation,
                                           preprocess=preprocess,
                                           boot_counter=(MAIN if which == "main" else AMBIENT)[0])
                bridge.save_model(model, path)
            self._models[key] = model
        return self._models[key]

    def calibration(self, model: Any, which: str = "main") -> Any:
        """The calibration for ``model``: frames at J_1 on the test power-up, reference lighting."""
        key = (id(model), which)
        if key not in self._calibrations:
            cfg = self.cfg
            q1 = grid_poses(cfg)[:1]
            n = cfg["reference"]["calibration_frames"]
            lighting = cfg["scene"]["ambient"] if which == "main" else \
                cfg["ambient"]["reference_lighting"]
            power_up = (MAIN if which == "main" else AMBIENT)[1]
            out = self._render_chunked(f"calibration_{which}", q1, None, lighting=lighting,
                                       power_up=power_up, three_bounce=cfg["scene"]["three_bounce"],
                                       n_frames=n)
            self._calibrations[key] = bridge.calibrate(model, out["counts"][0], power_up)
        return self._calibrations[key]

    # -- detection ----------------------------------------------------------------------------

    def detect(self, caps: Captures, model: Any, which: str = "main",
               **params: Any) -> dict[str, np.ndarray]:
        """Run the detector on every capture.

        Parameters
        ----------
        params:
            Overrides of the configured method parameters (``t``, ``c``, ``preprocess``,
            ``calibrate``, ``trim``, ``interpolation``).

        Returns
        -------
        dict
            ``distance_m`` (N,) closest detection, NaN when nothing was detected;
            ``detected`` (N,) bool; ``out_of_range`` (N,) bool.
        """
        m = self.cfg["method"]
        full = {"t": m["t"], "c": m["c"]}
        full.update(params)
        calib = self.calibration(model, which)
        return bridge.detect(model, calib, caps.counts, caps.scen.q, full)
