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

__all__ = ["SimBackend", "build_model", "save_model", "load_model", "calibrate", "detect"]


class SimBackend:
    """Renders captures of the simulated UR5 + TMF8820 (tofprox.sim) for the evaluation.

    One :class:`tofprox.sim.scene.SimScene` per (finish, three-bounce) pair; the power-up state
    of power-up ``k`` is drawn from the run's stream ``("power", k)``, so every data set rendered
    "on power-up k" sees the same gain, time shift and crosstalk.
    """

    def __init__(self, cfg: EvalConfig) -> None:
        self.cfg = cfg
        self._scenes: dict[tuple[str, bool], Any] = {}

    def _scene(self, finish: str, three_bounce: bool) -> Any:
        from tofprox.sim.renderer import Radiometry
        from tofprox.sim.robot_model import SensorMount
        from tofprox.sim.scene import SimScene
        from tofprox.sim.world import SimWorld

        key = (finish, three_bounce)
        if key not in self._scenes:
            sc = self.cfg["scene"]
            mount = SensorMount(x=sc["mount_x_cm"] / 100, height=sc["mount_height_cm"] / 100,
                                tilt_deg=sc["mount_tilt_deg"])
            world = SimWorld(q0=np.asarray(self.cfg.home_rad()), mount=mount, finish=finish)
            gain = float(sc["nlos_gain"]) if three_bounce else 0.0
            self._scenes[key] = SimScene(world, n_side=sc["n_side"],
                                         radiometry=Radiometry(nlos_gain=gain))
        return self._scenes[key]

    def power_state(self, power_up: int) -> Any:
        """The sensor's state on power-up ``power_up`` (gain, time shift, crosstalk scale)."""
        from tofprox.sim.electronics import PowerState

        return PowerState.draw(stream_rng(self.cfg.seed, "power", power_up))

    def render(self, q: np.ndarray, scen: Scenarios | None, *, lighting: str, finish: str,
               power_up: int, three_bounce: bool, n_frames: int,
               rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Render noisy frames of rows ``q`` (and the objects of ``scen``, if given).

        Returns
        -------
        dict
            ``counts`` ``(N, n_frames, 128)`` uint32 (detection channel); ``truth_m`` ``(N,)``
            ground-truth distance from the sensor to the object's closest point (NaN without
            object); ``onchip_m`` ``(N, 2)`` the on-chip stand-in's two distances of the first
            frame, m (NaN where it reports none).
        """
        from tofprox.sim.electronics import sample_counts
        from tofprox.sim.objects import place_on_link
        from tofprox.sim.onchip import onchip_distances
        from tofprox.sim.scenarios import paper_object

        scene = self._scene(finish, three_bounce)
        power = self.power_state(power_up)
        n = len(q)
        truth = np.full(n, np.nan)
        has = scen.has_object if scen is not None else np.zeros(n, dtype=bool)
        mean = np.zeros((n, 128))
        empty = np.flatnonzero(~has)
        if empty.size:
            mean[empty] = scene.render_mean(q[empty], objects=(), power=power,
                                            ambient=lighting)[:, 0]
        for i in np.flatnonzero(has):
            placed, gt = place_on_link(paper_object(str(scen.kind[i])),
                                       float(scen.distance_m[i]), float(scen.proximity_m[i]),
                                       mount=scene.world.mount)
            truth[i] = gt
            mean[i] = scene.render_mean(q[i:i + 1], objects=(placed,), power=power,
                                        ambient=lighting)[0, 0]
        counts = sample_counts(mean, rng, n_frames)
        mm, _ = onchip_distances(counts[:, 0])
        onchip = np.where(mm > 0, mm / 1000.0, np.nan)
        return {"counts": counts, "truth_m": truth, "onchip_m": onchip}


def build_model(q: np.ndarray, frames: np.ndarray, grid: dict, *, interpolation: str,
                preprocess: bool, boot_counter: int) -> Any:
    raise NotImplementedError("tofprox.method not wired yet")


def save_model(model: Any, path: Path) -> None:
    raise NotImplementedError("tofprox.method not wired yet")


def load_model(path: Path) -> Any:
    raise NotImplementedError("tofprox.method not wired yet")


def calibrate(model: Any, frames: np.ndarray, boot_counter: int) -> Any:
    raise NotImplementedError("tofprox.method not wired yet")


def detect(model: Any, calibration: Any, counts: np.ndarray, q: np.ndarray,
           params: dict[str, Any]) -> dict[str, np.ndarray]:
    raise NotImplementedError("tofprox.method not wired yet")
