# SPDX-License-Identifier: MIT
"""Primitive model of the UR5 links, the end effector and the sensor mount.

Placements and radii are sensor-model.md §2.4 (collision meshes + measured radii), in
the ROS link frames; housings carry +2 mm of radius for their covers [G]. Each tube is a
cylinder along its link's −x. Materials: tubes taped (the paper's setup) or bare brushed
aluminium; housings painted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tofprox.sim.geometry import Box, Cylinder
from tofprox.sim.kinematics import rot_y, translate
from tofprox.sim.materials import MATERIALS, Material
from tofprox.sim.parts import Part
from tofprox.sim.zones import DETECTION_ZONE

__all__ = ["COVER", "FOREARM_TUBE_RADIUS", "FOREARM_TUBE_Z", "FOREARM_LENGTH", "ur5_parts",
           "end_effector_parts", "SensorMount"]

#: Extra radius (m) on housings for their covers [G].
COVER = 0.002
FOREARM_TUBE_RADIUS = 0.038
FOREARM_TUBE_Z = 0.0165
FOREARM_LENGTH = 0.39225

_ALONG_X = rot_y(np.pi / 2)  # local z → link +x


def ur5_parts(finish: str = "taped") -> list[Part]:
    """The UR5's primitives.

    Parameters
    ----------
    finish:
        ``"taped"`` (tubes covered in masking tape, as in the paper) or ``"bare"``
        (brushed aluminium, strongly specular).
    """
    if finish not in ("taped", "bare"):
        raise ValueError(f"unknown robot finish {finish!r}; use 'taped' or 'bare'")
    tube = MATERIALS["masking_tape" if finish == "taped" else "brushed_aluminium"]
    housing = MATERIALS["painted_housing"]
    h = 0.060 + COVER
    return [
        Part("upper_arm_tube", Cylinder(0.0504, -0.425, 0.0), translate(0, 0, 0.13585) @ _ALONG_X,
             tube, "upper_arm_link", True),
        Part("shoulder_housing", Cylinder(h, 0.071, 0.204), np.eye(4), housing, "upper_arm_link", True),
        Part("elbow_housing_upper", Cylinder(h, 0.071, 0.204), translate(-0.425, 0, 0), housing,
             "upper_arm_link", True),
        Part("forearm_tube", Cylinder(FOREARM_TUBE_RADIUS, -0.392, 0.0),
             translate(0, 0, FOREARM_TUBE_Z) @ _ALONG_X, tube, "forearm_link", True),
        Part("elbow_housing_fore", Cylinder(0.058 + COVER, -0.041, 0.071), np.eye(4), housing,
             "forearm_link", True),
        # Axisymmetric about the joint-4 axis, so fixed to the forearm although half of it turns with q4.
        Part("wrist1_column", Cylinder(0.040 + COVER, -0.041, 0.149), translate(-FOREARM_LENGTH, 0, 0),
             housing, "forearm_link", True),
        Part("wrist2_housing", Cylinder(0.045 + COVER, -0.057, 0.048), np.eye(4), housing,
             "wrist_2_link", True),
        Part("wrist3_flange", Cylinder(0.0375, -0.0345, 0.0), np.eye(4), housing, "wrist_3_link", True),
    ]


def end_effector_parts(size=(0.08, 0.05, 0.12), offset: float = 0.06,
                       material: Material = MATERIALS["grey_plastic"]) -> list[Part]:
    """A box end effector on wrist_3, centred ``offset`` m along the tool z (§2.6, [G])."""
    return [Part("end_effector", Box(tuple(size)), translate(0, 0, offset), material, "wrist_3_link", True)]


@dataclass(frozen=True)
class SensorMount:
    """Where the sensor sits on the forearm (default: looking along the link to the wrist, §2.5).

    Attributes
    ----------
    link:
        Parent link name (the geometry below assumes ``forearm_link``).
    x:
        Position along the link's x axis, m (−0.07: just past the elbow housing, §2.5).
    height:
        Height of the sensor's optical centre above the tube surface, m. Default 0.04: the
        paper's "the sensor is 4 cm from the robot surface" (§Sensor Field-of-View).
    tilt_deg:
        Boresight tilt away from the tube (positive), degrees. Default −3.54° (toward the
        tube by half the detection zone's height): the zone's far edge then runs parallel to
        the tube surface, our reading of the paper's "top edge of the FoV aligned with the
        surface", so the zone covers 0–4 cm above the arm (the paper detects up to ≈4 cm)
        and reaches the tube ≈0.32 m out. sensor-model.md §2.5 guessed 0.012 m and 3–5° away.
    azimuth_deg:
        Side of the tube, as an angle about the tube axis from the link's +z (the side the
        wrist-1 column rises on) toward the link's +y, degrees.
    yaw_deg:
        Boresight turned sideways (about the sensor's "up" axis), degrees. Default 8° [G]:
        looking straight along the link from the +z side, the wrist-1 column fills the whole
        10° zone in every pose of the reference grid, so the readings would not depend on
        q4–q6 at all; turned 8°, the zone sees the column's edge (always) and, past it, the
        wrist-2 housing, flange and end effector as q4–q6 move them. Sensitivity (full
        evaluation, 2026-12): at 4° the base FPR between grid nodes falls from ≈0.09 to
        0.013 (paper 0.002), but only because the static column then fills the zone and the
        readings vary by ≈1 % over the whole grid (TPR 0.99 vs the paper's 0.79); 8° is kept
        until a photo or drawing of the paper's mount settles the yaw.
    """

    link: str = "forearm_link"
    x: float = -0.07
    height: float = 0.04
    tilt_deg: float = -float(np.degrees(DETECTION_ZONE.height / 2))
    azimuth_deg: float = 0.0
    yaw_deg: float = 8.0

    @property
    def radial(self) -> np.ndarray:
        """Unit vector (link frame) from the tube axis toward the sensor."""
        a = np.deg2rad(self.azimuth_deg)
        return np.array([0.0, np.sin(a), np.cos(a)])

    def pose(self) -> np.ndarray:
        """``(4, 4)`` sensor frame in the link frame; the sensor looks along its +z.

        Sensor +y points away from the tube (the zone table's "up"), so the boresight is the
        link's −x tipped by ``tilt_deg`` toward the radial direction.
        """
        t = np.deg2rad(self.tilt_deg)
        e = self.radial
        z_axis = np.array([-np.cos(t), 0.0, 0.0]) + np.sin(t) * e
        y_axis = np.array([np.sin(t), 0.0, 0.0]) + np.cos(t) * e
        if self.yaw_deg:
            w = np.deg2rad(self.yaw_deg)
            k = y_axis  # rotate the boresight sideways about the sensor's "up" axis
            z_axis = (z_axis * np.cos(w) + np.cross(k, z_axis) * np.sin(w)
                      + k * np.dot(k, z_axis) * (1 - np.cos(w)))
        x_axis = np.cross(y_axis, z_axis)
        out = np.eye(4)
        out[:3, 0], out[:3, 1], out[:3, 2] = x_axis, y_axis, z_axis
        out[:3, 3] = np.array([self.x, 0.0, FOREARM_TUBE_Z]) + (FOREARM_TUBE_RADIUS + self.height) * e
        return out
