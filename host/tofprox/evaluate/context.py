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
from concurrent.futures import ProcessPoolExecutor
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
from tofprox.evaluate.zone_context import ZoneMixin

__all__ = ["Context", "Captures", "Setup", "ZONED_DATASETS"]

#: Data sets rendered with every zone when ``[scene].zones`` is 9: what the nine-zone rows of
#: ``side_by_side`` and ``fov`` read (their still sequences too). Every other data set, and the
#: paper's eight experiments, read the centre zone only; in these data sets it is the same frame.
ZONED_DATASETS = ("robot_only", "tpr", "fov", "ambient_halogen", "ambient_tpr_halogen",
                  "reference_main", "reference_ambient", "calibration_main", "calibration_ambient")

_WORKER_BACKENDS: dict[str, bridge.SimBackend] = {}


def _render_job(cfg: EvalConfig, q: np.ndarray, sub: Scenarios | None, kwargs: dict,
                seed_names: tuple) -> dict[str, np.ndarray]:
    """One chunk rendered in a worker process (its own SimBackend, reused across chunks).

    The chunk's noise comes from its own named stream, so where it runs does not change it."""
    key = cfg.digest()
    if key not in _WORKER_BACKENDS:
        _WORKER_BACKENDS[key] = bridge.SimBackend(cfg)
    return _WORKER_BACKENDS[key].render(q, sub, rng=stream_rng(*seed_names), **kwargs)


@dataclass(frozen=True)
class Setup:
    """One physical setup with its own reference sweep.

    Attributes
    ----------
    name:
        "main", "ambient" or "nlos".
    lighting:
        Ambient preset of the reference sweep and of the calibration frames.
    finish:
        Robot tube finish ("taped" or "bare").
    three_bounce:
        Three-bounce NLOS paths on.
    power_ups:
        (reference power-up, test power-up): the sensor is power-cycled between them.
    """

    name: str
    lighting: str
    finish: str
    three_bounce: bool
    power_ups: tuple[int, int]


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
    zones:
        ``(N, 9, 128)`` every zone of the same frames (zone z at index z; ``counts`` is zone 4),
        or None when the data set was rendered with the centre zone only.
    """

    scen: Scenarios
    counts: np.ndarray
    truth_m: np.ndarray
    onchip_m: np.ndarray
    zones: np.ndarray | None = None

    def subset(self, keep: np.ndarray) -> "Captures":
        """The captures selected by a boolean mask or an index array."""
        return Captures(self.scen.subset(keep), self.counts[keep], self.truth_m[keep],
                        self.onchip_m[keep], None if self.zones is None else self.zones[keep])


class Context(ZoneMixin):
    """Lazily rendered, cached inputs of the experiments (every zone's: :class:`ZoneMixin`).

    Parameters
    ----------
    cfg:
        The configuration.
    store:
        The output directory.
    progress:
        Show tqdm progress bars.
    """

    def __init__(self, cfg: EvalConfig, store: OutputStore, progress: bool = True, workers: int = 1) -> None:
        self.cfg = cfg
        self.workers = max(1, int(workers))
        self._pool: ProcessPoolExecutor | None = None
        self.store = store
        self.progress = progress
        self._captures: dict[str, Captures] = {}
        self._models: dict[tuple, Any] = {}
        self._calibrations: dict[tuple, Any] = {}
        self._sweeps: dict[str, np.ndarray] = {}
        self._zone_models: dict[tuple, dict[int, Any]] = {}
        self._zone_calibrations: dict[str, dict[int, Any]] = {}
        self.detectors = bridge.DetectorCache()
        #: Matched operating points found so far ({key: point}, see side_by_side's rows).
        self.matched: dict[tuple, dict] = {}
        self.sim = bridge.SimBackend(cfg)
        sc = cfg["scene"]
        self.setups = {
            "main": Setup("main", sc["ambient"], sc["finish"], sc["three_bounce"], (0, 1)),
            "ambient": Setup("ambient", cfg["ambient"]["reference_lighting"], sc["finish"],
                             sc["three_bounce"], (2, 3)),
            "nlos": Setup("nlos", sc["ambient"], cfg["nlos"]["finish"], True, (4, 5)),
        }

    def nlos_is_main(self) -> bool:
        """The NLOS setup equals the main one (then its captures and model are shared)."""
        a, b = self.setups["nlos"], self.setups["main"]
        return (a.lighting, a.finish, a.three_bounce) == (b.lighting, b.finish, b.three_bounce)

    # -- rendering ----------------------------------------------------------------------------

    def zones_of(self, name: str) -> int:
        """Zones rendered for data set ``name``: ``[scene].zones`` for :data:`ZONED_DATASETS`
        (and their still sequences), else 1."""
        base = name.split("_seq")[0]
        return int(self.cfg["scene"]["zones"]) if base in ZONED_DATASETS else 1

    def _render_chunked(self, name: str, q: np.ndarray, scen: Scenarios | None, *,
                        lighting: str, finish: str, power_up: int, three_bounce: bool,
                        n_frames: int, noise: str | None = None) -> dict[str, np.ndarray]:
        """Render rows in chunks, reusing chunks already in the cache; concatenates the chunks.

        ``noise`` names the Poisson noise stream (default: the data set's name); data sets that
        share it differ only in what was rendered, not in the noise draw. With nine zones
        (:meth:`zones_of`) the result holds ``zones`` ``(N, F, 9, 128)`` and ``counts`` is its
        centre zone (a view).
        """
        size = self.cfg["run"]["chunk"]
        n = len(q)
        n_chunks = max(1, math.ceil(n / size))
        parts: list[dict[str, np.ndarray] | None] = [self.store.load_chunk(name, i) for i in range(n_chunks)]
        todo = [i for i, p in enumerate(parts) if p is None]
        bar = tqdm(total=n, desc=f"render {name}", unit="capture", disable=not self.progress,
                   leave=False)
        kwargs = {"lighting": lighting, "finish": finish, "power_up": power_up,
                  "three_bounce": three_bounce, "n_frames": n_frames, "zones": self.zones_of(name)}

        def job(i: int):
            rows = slice(i * size, min(n, (i + 1) * size))
            sub = scen.subset(np.arange(n)[rows]) if scen is not None else None
            return q[rows], sub, (self.cfg.seed, "render", noise or name, i)

        if self.workers > 1 and len(todo) > 1:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(max_workers=self.workers)
            futures = {i: self._pool.submit(_render_job, self.cfg, *job(i)[:2], kwargs, job(i)[2]) for i in todo}
            for i in todo:  # in chunk order, so the store and the result are as in a serial run
                parts[i] = futures[i].result()
                self.store.save_chunk(name, i, parts[i])
                bar.update(len(parts[i]["truth_m"]))
        else:
            for i in todo:
                qi, sub, names = job(i)
                parts[i] = self.sim.render(qi, sub, rng=stream_rng(*names), **kwargs)
                self.store.save_chunk(name, i, parts[i])
                bar.update(len(qi))
        bar.close()
        out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        if "zones" in out:
            out["counts"] = out["zones"][:, :, bridge.CENTRE_ZONE]
        return out

    def close(self) -> None:
        """Shut the worker pool down (if one was started)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def captures(self, name: str) -> Captures:
        """A test data set by name (see :meth:`_scenarios_for`)."""
        if name not in self._captures:
            scen, setup, lighting, three_bounce = self._scenarios_for(name)
            # Three-bounce on/off captures share their noise, so they differ only in the paths.
            noise = "nlos_objects" if name.startswith("nlos_objects_") else None
            out = self._render_chunked(name, scen.q, scen, lighting=lighting, finish=setup.finish,
                                       power_up=setup.power_ups[1], three_bounce=three_bounce,
                                       n_frames=1, noise=noise)
            zones = out["zones"][:, 0] if "zones" in out else None
            self._captures[name] = Captures(scen, out["counts"][:, 0, :], out["truth_m"],
                                            out["onchip_m"], zones)
        return self._captures[name]

    def sequences(self, name: str, n_poses: int, n_frames: int) -> tuple[Captures, np.ndarray]:
        """Still sequences: the first ``n_poses`` rows of data set ``name`` (same poses and
        objects), each rendered ``n_frames`` times with fresh noise on the test power-up.

        Returns ``(captures, sequence)``: captures of ``n_poses * n_frames`` frames, the frames of
        one pose contiguous and in time order; ``sequence`` (N,) the pose index of each frame.
        """
        key = f"{name}_seq{n_poses}x{n_frames}"
        if key not in self._captures:
            scen, setup, lighting, three_bounce = self._scenarios_for(name)
            n = min(n_poses, len(scen))
            sub = scen.subset(np.arange(n))
            out = self._render_chunked(key, sub.q, sub, lighting=lighting, finish=setup.finish,
                                       power_up=setup.power_ups[1], three_bounce=three_bounce,
                                       n_frames=n_frames)
            rep = np.repeat(np.arange(n), n_frames)
            zones = out["zones"].reshape(-1, *out["zones"].shape[2:]) if "zones" in out else None
            self._captures[key] = Captures(sub.subset(rep), out["counts"].reshape(-1, out["counts"].shape[-1]),
                                           out["truth_m"][rep], out["onchip_m"][rep], zones)
        caps = self._captures[key]
        return caps, np.repeat(np.arange(len(caps.scen) // n_frames), n_frames)

    def _scenarios_for(self, name: str) -> tuple[Scenarios, Setup, str, bool]:
        """(scenarios, setup, lighting of the test captures, three-bounce on) of a data set."""
        cfg = self.cfg
        main = self.setups["main"]
        if name == "robot_only":
            n = cfg["self_detection"]["n_poses"]
            return robot_only(cfg, n, "robot_only"), main, main.lighting, main.three_bounce
        if name == "grid_nodes":
            q = grid_poses(cfg)
            nan = np.full(len(q), np.nan)
            scen = Scenarios(q, np.full(len(q), "", dtype=object), nan, nan.copy())
            return scen, main, main.lighting, main.three_bounce
        if name == "tpr":
            return tpr_captures(cfg), main, main.lighting, main.three_bounce
        if name == "fov":
            return fov_captures(cfg), main, main.lighting, main.three_bounce
        if name.startswith("nlos_"):
            nl = self.setups["nlos"]
            if name == "nlos_robot_only":
                n = cfg["self_detection"]["n_poses"]
                return robot_only(cfg, n, "robot_only"), nl, nl.lighting, True
            fov = fov_captures(cfg)
            keep = np.isin(np.round(fov.proximity_m * 100, 6), cfg["nlos"]["proximities_cm"])
            if name == "nlos_objects_on":
                return fov.subset(keep), nl, nl.lighting, True
            if name == "nlos_objects_off":
                return fov.subset(keep), nl, nl.lighting, False
        if name.startswith("ambient_tpr_"):  # the object captures, on the ambient setup
            amb = self.setups["ambient"]
            return tpr_captures(cfg), amb, name.removeprefix("ambient_tpr_"), amb.three_bounce
        if name.startswith("ambient_"):
            amb = self.setups["ambient"]
            n = cfg["ambient"]["n_poses"]
            return (robot_only(cfg, n, "ambient_poses"), amb, name.removeprefix("ambient_"),
                    amb.three_bounce)
        raise KeyError(f"no data set named {name!r}")

    # -- reference models and calibration -----------------------------------------------------

    def _setup(self, which: str) -> Setup:
        if which == "nlos" and self.nlos_is_main():
            return self.setups["main"]
        return self.setups[which]

    def _sweep(self, setup: Setup) -> dict[str, np.ndarray]:
        """Reference sweep frames on the full grid: ``counts`` ``(P, F, 128)`` (centre zone) and,
        with nine zones, ``zones`` ``(P, F, 9, 128)``."""
        if setup.name not in self._sweeps:
            cfg = self.cfg
            out = self._render_chunked(f"reference_{setup.name}", grid_poses(cfg), None,
                                       lighting=setup.lighting, finish=setup.finish,
                                       power_up=setup.power_ups[0],
                                       three_bounce=setup.three_bounce,
                                       n_frames=cfg["reference"]["n_frames"])
            self._sweeps[setup.name] = out
        return self._sweeps[setup.name]

    def model(self, subsample: int = 1, preprocess: bool = True, which: str = "main") -> Any:
        """The reference model of a setup (built once from its sweep, cached in the output
        directory), sub-sampled to every ``subsample``-th grid value per joint."""
        setup = self._setup(which)
        key = (setup.name, preprocess)
        if key not in self._models:
            path = self.store.model_path(f"{setup.name}-p{int(preprocess)}")
            if path.exists():
                model = bridge.load_model(path)
            else:
                model = bridge.build_model(grid_poses(self.cfg), self._sweep(setup)["counts"],
                                           self.cfg.grid_rad(), preprocess=preprocess,
                                           boot_counter=setup.power_ups[0])
                bridge.save_model(model, path)
            self._models[key] = model
        if subsample == 1:
            return self._models[key]
        sub = key + (subsample,)
        if sub not in self._models:
            self._models[sub] = bridge.subsample_model(self._models[key], subsample)
        return self._models[sub]

    def calibration(self, which: str = "main", preprocess: bool = True) -> Any:
        """The calibration of a setup: frames at J_1 on the test power-up, reference lighting.

        h_calib = M_1 - h_ref uses the raw mean of the first grid pose, which every model of a
        setup shares (sub-sampling keeps the first pose), so one calibration serves them all.
        """
        setup = self._setup(which)
        key = (setup.name, preprocess)
        if key not in self._calibrations:
            model = self.model(preprocess=preprocess, which=which)
            self._calibrations[key] = bridge.calibrate(model, self._calibration_frames(setup)["counts"][0],
                                                       setup.power_ups[1])
        return self._calibrations[key]

    def _calibration_frames(self, setup: Setup) -> dict[str, np.ndarray]:
        """The calibration frames at J_1 (test power-up, reference lighting), as rendered."""
        return self._render_chunked(f"calibration_{setup.name}", grid_poses(self.cfg)[:1], None,
                                    lighting=setup.lighting, finish=setup.finish,
                                    power_up=setup.power_ups[1], three_bounce=setup.three_bounce,
                                    n_frames=self.cfg["reference"]["calibration_frames"])

    # -- detection ----------------------------------------------------------------------------

    def detector(self) -> str:
        """The detector of the paper's eight experiments: the paper's method unless
        ``[method].detector`` is "tofprox" (with "both", ``side_by_side`` adds tofprox's)."""
        return "tofprox" if self.cfg["method"]["detector"] == "tofprox" else "paper"

    def detect(self, caps: Captures, model: Any, which: str = "main", detector: str | None = None,
               variant: Any = None, **params: Any) -> dict[str, np.ndarray]:
        """Run a detector on every capture.

        Parameters
        ----------
        detector:
            "paper" or "tofprox" (default :meth:`detector`).
        variant:
            tofprox's feature switches (a TofproxParams; default every feature on).
        params:
            Overrides of the configured method parameters (``t``, ``c``, ``preprocess``,
            ``calibrate``, ``trim``, ``interpolation``).

        Returns
        -------
        dict
            ``distance_m`` (N,) closest detection, NaN when nothing was detected;
            ``detected`` (N,) bool; ``out_of_range`` (N,) bool.
        """
        full = self._params(params)
        calib = self.calibration(which, full.get("preprocess", True))
        return bridge.detect(model, calib, caps.counts, caps.scen.q, full,
                             detector=detector or self.detector(), variant=variant,
                             cache=self.detectors)

    def margins(self, caps: Captures, model: Any, c_values: list[int], which: str = "main",
                detector: str | None = None, variant: Any = None, **params: Any) -> np.ndarray:
        """``(N, C)`` decision margins of :meth:`detect` (:func:`bridge.run_margins`): the frame
        is detected at (t, c_values[k]) exactly when ``margins[:, k] < t``. ``params``: as for
        :meth:`detect` (e.g. ``interpolation``); t and c there do not change the margins."""
        full = self._params(params)
        return bridge.margins(model, self.calibration(which), caps.counts, caps.scen.q, full, c_values,
                              detector=detector or self.detector(), variant=variant, cache=self.detectors)

    def _params(self, params: dict[str, Any]) -> dict[str, Any]:
        """The configured method parameters with ``params`` overriding them."""
        m = self.cfg["method"]
        return {"t": m["t"], "c": m["c"], "interpolation": m["interpolation"], **params}
