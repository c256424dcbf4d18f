# SPDX-License-Identifier: MIT
"""The only module of the evaluation that calls the simulator and the method.

Everything else in :mod:`tofprox.evaluate` sees plain arrays. The simulator and the method are
imported lazily so that configuration, scenario and report code (and their tests) load without
them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tofprox.evaluate.config import EvalConfig
from tofprox.evaluate.scenarios import Scenarios, stream_rng
from tofprox.zones import CENTRE_ZONE, N_ZONES

__all__ = ["SimBackend", "build_model", "subsample_model", "save_model", "load_model", "calibrate",
           "detect", "detect_zones", "margins", "run_margins", "DetectorCache", "N_ZONES", "CENTRE_ZONE"]



class SimBackend:
    """Renders captures of the simulated UR5 + TMF8820 (tofprox.sim) for the evaluation.

    One :class:`tofprox.sim.SimScene` per arm finish (three-bounce is chosen per render); the power-up state
    of power-up ``k`` is drawn from the run's stream ``("power", k)``, so every data set rendered
    "on power-up k" sees the same gain, time shift and crosstalk.
    """

    def __init__(self, cfg: EvalConfig) -> None:
        self.cfg = cfg
        self._scenes: dict[str, Any] = {}

    def _scene(self, finish: str) -> Any:
        from tofprox.sim import SensorMount, SimScene, SimWorld

        if finish not in self._scenes:
            sc = self.cfg["scene"]
            m = self.cfg.mount()
            mount = SensorMount(x=m["x_m"], height=m["height_m"], tilt_deg=m["tilt_deg"], yaw_deg=m["yaw_deg"])
            world = SimWorld(q0=np.asarray(self.cfg.home_rad()), finish=finish, mount=mount,
                             crosstalk=sc["crosstalk"])
            self._scenes[finish] = SimScene(world, n_side=sc["n_side"], nlos_gain=float(sc["nlos_gain"]),
                                            zone_blur_deg=float(sc["zone_blur_deg"]))
        return self._scenes[finish]

    def power_state(self, power_up: int) -> Any:
        """The sensor's state on power-up ``power_up`` (gain, time shift, crosstalk scale)."""
        from tofprox.sim import PowerState

        return PowerState.draw(stream_rng(self.cfg.seed, "power", power_up))

    def render(self, q: np.ndarray, scen: Scenarios | None, *, lighting: str, finish: str,
               power_up: int, three_bounce: bool, n_frames: int,
               rng: np.random.Generator, zones: int = 1) -> dict[str, np.ndarray]:
        """Render noisy frames of rows ``q`` (and the objects of ``scen``, if given).

        ``zones`` = 1 renders the detection zone (channel 5) alone; 9 renders all nine zones
        (channels 1..9) of the same frames. The layout is the simulator's ``"paper"`` one: the
        centre zone is the project's 10°-diagonal detection zone, which lies inside SPAD map 1's
        centre zone, and the other eight are map 1's. The centre zone's noise is drawn first
        from ``rng``, so its frames are bit-identical to a one-zone render; the other zones'
        noise follows from the same stream (independent per zone: frame gain and time jitter
        are not shared between zones, the pessimistic choice for a fused false-positive rate).

        Returns
        -------
        dict
            ``counts`` ``(N, n_frames, 128)`` uint32 (detection channel) when ``zones`` = 1,
            ``zones`` ``(N, n_frames, 9, 128)`` uint32 (zone z at index z) when 9;
            ``truth_m`` ``(N,)`` ground-truth distance from the sensor to the object's closest
            point (NaN without object); ``onchip_m`` ``(N, 2)`` the on-chip stand-in's two
            distances of the first frame in the centre zone, m (NaN where it reports none).
        """
        from tofprox.sim import DETECTION_CHANNEL
        from tofprox.sim import onchip_distances, paper_object, place_on_link, sample_counts
        from tofprox.sim.objects import footprint_lateral

        if zones not in (1, N_ZONES):
            raise ValueError(f"zones must be 1 or {N_ZONES}, got {zones}")
        scene = self._scene(finish)
        power = self.power_state(power_up)
        n = len(q)
        truth = np.full(n, np.nan)
        has = scen.has_object if scen is not None else np.zeros(n, dtype=bool)
        empty, rows = np.flatnonzero(~has), np.flatnonzero(has)
        placed = []
        for i in rows:
            # Within the zone's footprint along the arm (the paper's "along the robot arm"):
            # centred on where the (yawed) boresight passes at that distance.
            dist = float(scen.distance_m[i])
            lateral = footprint_lateral(dist, scene.world.mount) if self.cfg["scene"]["in_footprint"] else 0.0
            obj, gt = place_on_link(paper_object(str(scen.kind[i])), dist, float(scen.proximity_m[i]),
                                    lateral=lateral, mount=scene.world.mount)
            placed.append(obj)
            truth[i] = gt

        def mean_of(chans: tuple[int, ...]) -> np.ndarray:
            mean = np.zeros((n, len(chans), 128))
            if empty.size:
                mean[empty] = scene.render_mean(q[empty], chans, objects=(), power=power,
                                                ambient=lighting, three_bounce=three_bounce)
            if rows.size:
                mean[rows] = scene.render_mean_rows(q[rows], placed, chans, power=power,
                                                    ambient=lighting, three_bounce=three_bounce)
            return mean

        # The centre zone is cast on its own, so that it is bit-identical to a one-zone render.
        counts = sample_counts(mean_of((DETECTION_CHANNEL,))[:, 0], rng, n_frames)
        mm, _ = onchip_distances(counts[:, 0])
        out = {"truth_m": truth, "onchip_m": np.where(mm > 0, mm / 1000.0, np.nan)}
        if zones == 1:
            return {"counts": counts, **out}
        others = [z for z in range(N_ZONES) if z != CENTRE_ZONE]
        every = np.empty((n, n_frames, N_ZONES, 128), dtype=counts.dtype)
        every[:, :, CENTRE_ZONE] = counts
        every[:, :, others] = sample_counts(mean_of(tuple(z + 1 for z in others)), rng, n_frames)
        return {"zones": every, **out}


def _params(overrides: dict[str, Any]) -> Any:
    from tofprox.method import DetectionParams

    return DetectionParams(**overrides)


def build_model(q: np.ndarray, frames: np.ndarray, grid: dict, *, preprocess: bool,
                boot_counter: int) -> Any:
    """A :class:`tofprox.method.ReferenceModel` from a grid sweep.

    Parameters
    ----------
    q:
        ``(P, 6)`` grid poses, rad, C order; row 0 is J_1.
    frames:
        ``(P, F, 128)`` raw counts.
    grid:
        ``{"joints", "start", "step", "count"}`` (rad).
    preprocess:
        Build preprocessed (paper) or raw statistics (the "no preprocessing" ablation).
    boot_counter:
        Power-up the sweep was captured on (recorded in the metadata).
    """
    from tofprox.method import ReferenceModel

    return ReferenceModel.from_arrays(q, frames, params=_params({"preprocess": preprocess}),
                                      joint_indices=tuple(grid["joints"]), grid=grid,
                                      metadata={"boot_counter": int(boot_counter),
                                                "source": "tofprox eval (simulator)"})


def subsample_model(model: Any, k: int) -> Any:
    """The model on every k-th grid node per joint."""
    return model if k == 1 else model.subsample(k)


def save_model(model: Any, path: Path) -> None:
    """Write a model (versioned npz) atomically."""
    from tofprox.evaluate.store import atomic_write_bytes

    tmp = path.with_name(f".{path.name}.part.npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(tmp)
    atomic_write_bytes(path, lambda f: f.write(tmp.read_bytes()))
    tmp.unlink()


def load_model(path: Path) -> Any:
    """Read a model written by :func:`save_model`."""
    from tofprox.method import ReferenceModel

    return ReferenceModel.load(path)


def calibrate(model: Any, frames: np.ndarray, boot_counter: int) -> Any:
    """Calibration (h_calib = M_1 - mean of ``frames`` at J_1) for the test power-up."""
    from tofprox.method import calibrate as method_calibrate

    return method_calibrate(model, frames, boot_counter)


class DetectorCache:
    """Detectors of one run, built once per (model, calibration, detector, feature switches,
    parameters other than t and c) and re-thresholded for every (t, c) of a search.

    tofprox's detector builds its expected-histogram tables at construction (~0.5 s on the
    full grid) and they do not depend on t or c; the paper's is cheap to build and is built
    anew. The cache holds the models it keys on, so their ids stay valid.
    """

    def __init__(self) -> None:
        self._built: dict[tuple, tuple[Any, Any, Any]] = {}

    def get(self, model: Any, calibration: Any, params: dict[str, Any], detector: str,
            variant: Any = None) -> Any:
        """The detector of ``params`` (DetectionParams fields) on ``model``."""
        from dataclasses import replace

        from tofprox.method import TofproxParams, make_detector

        p = _params(params)
        calib = calibration if p.calibrate else None
        if detector != "tofprox":
            return make_detector(detector, model, p, calib)
        rest = tuple(sorted((k, repr(v)) for k, v in params.items() if k not in ("t", "c")))
        key = (id(model), id(calib), repr(variant), rest)
        if key not in self._built:
            full = replace(variant or TofproxParams(), base=p)
            self._built[key] = (model, calib, make_detector("tofprox", model, full, calib))
        return self._built[key][2].with_thresholds(p.t, p.c)


def _result(batch: Any) -> dict[str, np.ndarray]:
    distance = np.asarray(batch.distance_m, dtype=float)
    return {"distance_m": distance, "detected": np.isfinite(distance)}


def detect(model: Any, calibration: Any, counts: np.ndarray, q: np.ndarray,
           params: dict[str, Any], detector: str = "paper", variant: Any = None,
           cache: DetectorCache | None = None) -> dict[str, np.ndarray]:
    """Run a detector (:func:`tofprox.method.make_detector`) on a batch.

    Parameters
    ----------
    params:
        :class:`tofprox.method.DetectionParams` fields (t, c, preprocess, calibrate, trim,
        interpolation).
    detector:
        "paper" (the paper's method, exact) or "tofprox".
    variant:
        For "tofprox": a :class:`tofprox.method.TofproxParams` whose feature switches are used
        (its ``base`` is replaced by ``params``); default every feature on.
    cache:
        Reuse detectors across (t, c) (:class:`DetectorCache`); None builds one per call.

    Returns
    -------
    dict
        ``distance_m`` (N,) closest detection (NaN: none), ``detected`` (N,) bool,
        ``out_of_range`` (N,) bool (never counted as detected).
    """
    det = (cache or DetectorCache()).get(model, calibration, params, detector, variant)
    batch = det.detect(np.asarray(counts), np.asarray(q))
    return {**_result(batch), "out_of_range": np.asarray(batch.out_of_range, dtype=bool)}


def run_margins(p: np.ndarray, out_of_range: np.ndarray, c_values: list[int]) -> np.ndarray:
    """``(N, C)``: per frame and run length c, the smallest over all runs of c consecutive bins
    of the run's largest likelihood p; +inf out of range.

    A detector flags a frame at (t, c) when some run of ≥ c consecutive bins has p < t (the
    paper's rule, §IV-E, and tofprox's: :attr:`DetectionBatch.p`), i.e. exactly when this
    margin is < t. One detection pass then gives the decision at every (t, c) of a search;
    tests/evaluate/test_zones.py checks it against detecting at each point.
    """
    from numpy.lib.stride_tricks import sliding_window_view

    p = np.where(np.isnan(p), np.inf, np.asarray(p, dtype=float))
    out = np.empty((len(p), len(c_values)))
    for k, c in enumerate(c_values):
        if c > p.shape[1]:
            out[:, k] = np.inf
            continue
        out[:, k] = sliding_window_view(p, int(c), axis=1).max(axis=-1).min(axis=1)
    out[np.asarray(out_of_range, dtype=bool)] = np.inf
    return out


def margins(model: Any, calibration: Any, counts: np.ndarray, q: np.ndarray, params: dict[str, Any],
            c_values: list[int], detector: str = "paper", variant: Any = None,
            cache: DetectorCache | None = None) -> np.ndarray:
    """:func:`run_margins` of one detection pass (``params``' t and c do not change p)."""
    det = (cache or DetectorCache()).get(model, calibration, params, detector, variant)
    batch = det.detect(np.asarray(counts), np.asarray(q))
    return run_margins(batch.p, batch.out_of_range, c_values)


def detect_zones(models: dict[int, Any], calibrations: dict[int, Any], zones: np.ndarray,
                 q: np.ndarray, params: dict[str, Any], detector: str = "paper",
                 cache: DetectorCache | None = None) -> dict[str, np.ndarray]:
    """One detector per zone (its own model and calibration, the same t and c), fused by
    :class:`tofprox.method.ZoneFusion`: the closest detection over the zones and its zone.

    Parameters
    ----------
    models, calibrations:
        ``{zone: ReferenceModel}`` and ``{zone: Calibration}`` (zones 0..8).
    zones:
        ``(N, 9, 128)`` raw counts, zone z at index z.

    Returns
    -------
    dict
        ``distance_m`` (N,) closest detection over the zones (NaN: none); ``detected`` (N,);
        ``zone`` (N,) int, the zone of that detection (-1: none); ``per_zone_detected``
        ``(N, 9)`` bool, each zone's own decision; ``out_of_range`` (N,) bool, a pose outside
        the reference grid (every zone shares the grid).
    """
    from tofprox.method import TofproxParams, ZoneFusion

    cache = cache or DetectorCache()
    # tofprox's detector reads zone z's own planar bin->metre map (the paper's method has one map).
    dets = {z: cache.get(models[z], calibrations[z], params, detector,
                         TofproxParams(zone=int(z)) if detector == "tofprox" else None) for z in models}
    fused = ZoneFusion(dets).detect(np.asarray(zones), np.asarray(q))
    per = np.zeros((len(q), N_ZONES), dtype=bool)
    for z, b in fused.per_zone.items():
        per[:, z] = np.isfinite(np.asarray(b.distance_m, dtype=float))
    out_of_range = np.asarray(fused.per_zone[min(fused.per_zone)].out_of_range, dtype=bool)
    return {**_result(fused), "zone": np.asarray(fused.zone, dtype=int), "per_zone_detected": per,
            "out_of_range": out_of_range}
