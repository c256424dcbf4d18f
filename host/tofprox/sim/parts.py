# SPDX-License-Identifier: MIT
"""Scene parts (a primitive + pose + material on a parent frame), closest-point distances."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tofprox.sim.geometry import Box, Capsule, Cylinder, Disk, Sphere
from tofprox.sim.materials import Material

__all__ = ["Part", "WORLD", "closest_distance"]

#: Parent name of parts fixed in the world (robot base) frame.
WORLD = "world"


@dataclass(frozen=True)
class Part:
    """One primitive of the scene.

    Attributes
    ----------
    name:
        Label (e.g. ``"forearm_tube"``).
    shape:
        A primitive from :mod:`tofprox.sim.geometry`.
    pose:
        ``(4, 4)`` pose of the primitive's local frame in its parent frame (m).
    material:
        Reflectance.
    parent:
        A UR5 link name from :data:`tofprox.sim.kinematics.LINKS` or :data:`WORLD`.
    robot:
        True for the robot and its end effector (known objects), False for external objects.
    """

    name: str
    shape: object
    pose: np.ndarray
    material: Material
    parent: str = WORLD
    robot: bool = False

    def moved(self, pose: np.ndarray, parent: str | None = None) -> "Part":
        """A copy placed at ``pose @ self.pose`` (optionally on another parent)."""
        return Part(self.name, self.shape, np.asarray(pose) @ self.pose, self.material,
                    self.parent if parent is None else parent, self.robot)


def _shape_distance(shape, p: np.ndarray) -> np.ndarray:
    """Distance (m) from local points ``p`` (..., 3) to a solid primitive (0 inside)."""
    if isinstance(shape, Sphere):
        return np.maximum(np.linalg.norm(p, axis=-1) - shape.radius, 0.0)
    rho = np.hypot(p[..., 0], p[..., 1])
    z = p[..., 2]
    if isinstance(shape, Cylinder):
        dz = np.maximum(np.maximum(shape.z0 - z, z - shape.z1), 0.0)
        return np.hypot(np.maximum(rho - shape.radius, 0.0), dz)
    if isinstance(shape, Capsule):
        zc = np.clip(z, shape.z0, shape.z1)
        return np.maximum(np.hypot(rho, z - zc) - shape.radius, 0.0)
    if isinstance(shape, Disk):
        return np.hypot(np.maximum(rho - shape.radius, 0.0), z)
    if isinstance(shape, Box):
        q = np.abs(p) - np.asarray(shape.size) / 2
        return np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    raise TypeError(f"no distance function for {type(shape).__name__}")


def closest_distance(parts: list[Part], parent_poses: dict[str, np.ndarray], point: np.ndarray) -> float:
    """Distance (m) from a world point to the nearest surface of ``parts``.

    ``parent_poses`` maps parent names to ``(4, 4)`` world poses (include ``"world"``).
    """
    best = np.inf
    for part in parts:
        world_from_local = parent_poses[part.parent] @ part.pose
        local = np.linalg.solve(world_from_local, np.append(point, 1.0))[:3]
        best = min(best, float(_shape_distance(part.shape, local)))
    return best
