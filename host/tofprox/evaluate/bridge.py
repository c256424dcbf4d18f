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
from tofprox.evaluate.scenarios import Scenarios

__all__ = ["SimBackend", "build_model", "save_model", "load_model", "calibrate", "detect"]


class SimBackend:
    """Renders captures of the simulated UR5 + TMF8820 for the evaluation."""

    def __init__(self, cfg: EvalConfig) -> None:
        self.cfg = cfg

    def render(self, q: np.ndarray, scen: Scenarios | None, *, lighting: str, power_up: int,
               three_bounce: bool, n_frames: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Render noisy frames of rows ``q`` (and the objects of ``scen``, if given).

        Returns
        -------
        dict
            ``counts`` ``(N, n_frames, 128)`` uint32; ``truth_m`` ``(N,)`` ground-truth object
            distance (NaN without object); ``onchip_m`` ``(N, 2)`` on-chip distances of the first
            frame (NaN where none).
        """
        raise NotImplementedError("tofprox.sim batch API not wired yet")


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
