# SPDX-License-Identifier: MIT
"""Seeded scenario generation: which poses, objects, distances and proximities each data set holds.

A :class:`Scenarios` table lists one capture per row. Nothing here touches the simulator; the
captures are rendered elsewhere (:mod:`tofprox.evaluate.datasets`). Every random draw comes from
:func:`stream_rng`, a generator keyed by the run seed and a stream name, so that a data set does
not change when another data set or experiment is added, removed or resized.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from tofprox.evaluate.config import EvalConfig

__all__ = [
    "Scenarios",
    "stream_rng",
    "grid_axes",
    "grid_poses",
    "random_poses",
    "robot_only",
    "tpr_captures",
    "fov_captures",
]


def stream_rng(seed: int, *names: str | int) -> np.random.Generator:
    """A generator for one named stream of the run (independent of every other stream).

    Parameters
    ----------
    seed:
        The run's master seed.
    names:
        Stream path, e.g. ``("tpr", "poses")`` or ``("render", "ref", 3)``.
    """
    key = tuple(zlib.crc32(n.encode()) if isinstance(n, str) else int(n) for n in names)
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=key))


@dataclass(frozen=True)
class Scenarios:
    """One capture per row.

    Attributes
    ----------
    q:
        Joint states, ``(N, 6)``, rad.
    kind:
        Object kind per row (see ``OBJECT_KINDS``), or ``""`` for the robot alone; ``(N,)`` str.
    distance_m:
        Requested distance of the object from the sensor along the link, m (NaN if no object).
    proximity_m:
        Requested proximity of the object to the arm surface, m (NaN if no object).
    """

    q: np.ndarray
    kind: np.ndarray
    distance_m: np.ndarray
    proximity_m: np.ndarray

    def __len__(self) -> int:
        return len(self.q)

    @property
    def has_object(self) -> np.ndarray:
        """Boolean ``(N,)``: the row has an object."""
        return self.kind != ""

    def subset(self, mask: np.ndarray) -> "Scenarios":
        """The rows selected by a boolean mask or an index array."""
        return Scenarios(self.q[mask], self.kind[mask], self.distance_m[mask],
                         self.proximity_m[mask])


def grid_axes(cfg: EvalConfig, subsample: int = 1) -> list[np.ndarray]:
    """Per-joint grid values (rad) of the reference grid, keeping every ``subsample``-th value."""
    g = cfg.grid_rad()
    return [start + step * np.arange(0, count, subsample)
            for start, step, count in zip(g["start"], g["step"], g["count"])]


def grid_poses(cfg: EvalConfig, subsample: int = 1) -> np.ndarray:
    """All grid poses ``(P, 6)`` rad, the last grid joint varying fastest (C order)."""
    axes = grid_axes(cfg, subsample)
    mesh = np.meshgrid(*axes, indexing="ij")
    q = np.tile(np.asarray(cfg.home_rad()), (mesh[0].size, 1))
    for j, m in zip(cfg["reference"]["joints"], mesh):
        q[:, j] = m.ravel()
    return q


def random_poses(cfg: EvalConfig, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` joint states ``(n, 6)`` rad, uniform over the reference grid's range on its joints."""
    axes = grid_axes(cfg)
    q = np.tile(np.asarray(cfg.home_rad()), (n, 1))
    for j, ax in zip(cfg["reference"]["joints"], axes):
        q[:, j] = rng.uniform(ax[0], ax[-1], size=n)
    return q


def robot_only(cfg: EvalConfig, n: int, stream: str) -> Scenarios:
    """``n`` random robot-only captures (the self-detection / false-positive data sets)."""
    q = random_poses(cfg, n, stream_rng(cfg.seed, stream, "poses"))
    nan = np.full(n, np.nan)
    return Scenarios(q, np.full(n, "", dtype=object), nan, nan.copy())


def tpr_captures(cfg: EvalConfig) -> Scenarios:
    """The true-positive data set (paper §V-C): random pose, random distance, object conditions.

    Conditions are assigned round-robin (the counts per condition differ by at most one) and then
    shuffled; each row gets a uniform random distance in ``true_positive.distance_cm``.
    """
    tp = cfg["true_positive"]
    n = tp["n_captures"]
    rng = stream_rng(cfg.seed, "tpr", "placement")
    conds = tp["conditions"]
    order = rng.permutation(np.arange(n) % len(conds))
    lo, hi = tp["distance_cm"]
    q = random_poses(cfg, n, stream_rng(cfg.seed, "tpr", "poses"))
    kind = np.array([conds[i][0] for i in order], dtype=object)
    prox = np.array([conds[i][1] for i in order], dtype=float) / 100.0
    dist = rng.uniform(lo, hi, size=n) / 100.0
    return Scenarios(q, kind, dist, prox)


def fov_captures(cfg: EvalConfig) -> Scenarios:
    """The field-of-view data set (paper §V-E): objects × distances × proximities × repeats.

    Every cell is captured ``fov.repeats`` times at independent random poses.
    """
    fov = cfg["fov"]
    cells = [(o, d, p) for o in fov["objects"] for d in fov["distances_cm"]
             for p in fov["proximities_cm"] for _ in range(fov["repeats"])]
    n = len(cells)
    q = random_poses(cfg, n, stream_rng(cfg.seed, "fov", "poses"))
    kind = np.array([c[0] for c in cells], dtype=object)
    dist = np.array([c[1] for c in cells], dtype=float) / 100.0
    prox = np.array([c[2] for c in cells], dtype=float) / 100.0
    return Scenarios(q, kind, dist, prox)
