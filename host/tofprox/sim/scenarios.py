# SPDX-License-Identifier: MIT
"""Scenario helpers: the paper's reference grid, planar targets, random object placements."""

from __future__ import annotations

import numpy as np

from tofprox.sim.geometry import Box
from tofprox.sim.kinematics import translate
from tofprox.sim.materials import Material
from tofprox.sim.objects import FOAM_WIDTHS, SceneObject, finger, foam_strip, hand, place_on_link
from tofprox.sim.parts import Part
from tofprox.sim.robot_model import SensorMount
from tofprox.sim.world import HOME_Q

__all__ = ["GRID_STEP", "REFERENCE_GRID", "reference_grid", "planar_target", "random_grid_q",
           "PAPER_OBJECTS", "paper_object", "random_placement"]

#: The paper's reference grid (sensor-model.md §2.3): joints 4..6 (0-based 3, 4, 5), step π/12.
GRID_STEP = np.pi / 12
REFERENCE_GRID = {
    "joints": [3, 4, 5],
    "start": [-np.pi, -5 * np.pi / 6, -np.pi / 2],
    "step": [GRID_STEP] * 3,
    "count": [12, 16, 12],
}


def reference_grid(base_q=HOME_Q, grid: dict = REFERENCE_GRID) -> np.ndarray:
    """All grid joint vectors ``(P, 6)`` rad (2304 for the paper's grid), last joint fastest."""
    axes = [s + h * np.arange(c) for s, h, c in zip(grid["start"], grid["step"], grid["count"])]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    q = np.tile(np.asarray(base_q, float), (len(mesh), 1))
    q[:, grid["joints"]] = mesh
    return q


def random_grid_q(rng: np.random.Generator, n: int, base_q=HOME_Q, grid: dict = REFERENCE_GRID) -> np.ndarray:
    """``n`` joint vectors drawn uniformly inside the grid's bounds (the paper's test poses)."""
    lo = np.asarray(grid["start"])
    hi = lo + np.asarray(grid["step"]) * (np.asarray(grid["count"]) - 1)
    q = np.tile(np.asarray(base_q, float), (n, 1))
    q[:, grid["joints"]] = rng.uniform(lo, hi, (n, len(lo)))
    return q


def planar_target(distance: float, albedo: float = 0.75, mount: SensorMount = SensorMount(),
                  size: float = 2.0) -> SceneObject:
    """A fronto-parallel Lambertian plane ``distance`` m in front of the sensor (planar set)."""
    if distance <= 0:
        raise ValueError(f"plane distance must be > 0 m, got {distance}")
    board = Part("plane", Box((size, size, 0.01)), translate(0, 0, distance + 0.005), Material(albedo))
    return SceneObject(f"plane_{distance:.4f}m", (board,), mount.pose(), mount.link)


#: Object kinds of the paper's true-positive set and the proximities each was captured at (m).
PAPER_OBJECTS = {
    "finger": (0.0,),
    "hand": (0.0,),
    "foam_1cm": (0.0, 0.01, 0.02),
    "foam_2cm": (0.0, 0.01, 0.02),
    "foam_4cm": (0.0, 0.01, 0.02),
}


def paper_object(kind: str) -> SceneObject:
    """One of the paper's five objects by name (see :data:`PAPER_OBJECTS`)."""
    if kind == "finger":
        return finger()
    if kind == "hand":
        return hand()
    widths = {f"foam_{w * 100:g}cm": w for w in FOAM_WIDTHS}
    if kind in widths:
        return foam_strip(widths[kind])
    raise ValueError(f"unknown object {kind!r}; choose one of {', '.join(PAPER_OBJECTS)}")


def random_placement(rng: np.random.Generator, kind: str | None = None, d_range=(0.01, 0.28),
                     mount: SensorMount = SensorMount()) -> tuple[SceneObject, float, dict]:
    """A random paper-style capture: object, distance 1–28 cm along the link, proximity.

    Returns ``(placed_object, ground_truth_m, info)`` with info keys kind, distance, proximity.
    """
    kind = kind or str(rng.choice(list(PAPER_OBJECTS)))
    prox = float(rng.choice(PAPER_OBJECTS[kind]))
    dist = float(rng.uniform(*d_range))
    placed, gt = place_on_link(paper_object(kind), dist, prox, mount=mount)
    return placed, gt, {"kind": kind, "distance": dist, "proximity": prox}
