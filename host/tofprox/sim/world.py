# SPDX-License-Identifier: MIT
"""The shared simulated world: UR5 (with its joint trajectory over time), mount, objects.

:class:`SimRobot` writes the trajectory, :class:`SimSensor` reads ``q_at(t)`` during each
capture window, and :class:`tofprox.sim.scene.SimScene` renders any joint batch.
World frame = UR's Base frame (the ROS ``base_link_inertia``; ROS ``base_link`` is rotated
π about z from it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tofprox.sim.geometry import Box
from tofprox.sim.kinematics import translate
from tofprox.sim.materials import MATERIALS, Material
from tofprox.sim.objects import SceneObject
from tofprox.sim.parts import WORLD, Part
from tofprox.sim.robot_model import SensorMount, end_effector_parts, ur5_parts

__all__ = ["HOME_Q", "Trajectory", "trapezoid_duration", "SimWorld", "floor_plane"]

#: A default joint state inside the paper's reference grid (q4..q6 mid-range), rad.
HOME_Q = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 4, 0.0])


def trapezoid_duration(distance: float, speed: float, accel: float) -> float:
    """Duration (s) of a rest-to-rest trapezoidal (or triangular) move over ``distance`` rad."""
    if speed <= 0 or accel <= 0:
        raise ValueError(f"speed and accel must be > 0, got {speed}, {accel}")
    distance = abs(distance)
    if distance <= speed * speed / accel:
        return 2.0 * np.sqrt(distance / accel)
    return distance / speed + speed / accel


def _trapezoid_fraction(tau: float, duration: float, speed: float, accel: float, distance: float) -> float:
    """Fraction (0..1) of a trapezoidal move completed at time ``tau`` after its start."""
    if distance <= 0 or duration <= 0:
        return 1.0
    tau = min(max(tau, 0.0), duration)
    t_acc = min(speed / accel, duration / 2)
    v_peak = accel * t_acc
    if tau < t_acc:
        s = 0.5 * accel * tau * tau
    elif tau <= duration - t_acc:
        s = 0.5 * accel * t_acc * t_acc + v_peak * (tau - t_acc)
    else:
        rem = duration - tau
        s = distance - 0.5 * accel * rem * rem
    return min(max(s / distance, 0.0), 1.0)


@dataclass
class _Segment:
    t0: float
    duration: float
    q0: np.ndarray
    q1: np.ndarray
    speed: float
    accel: float


class Trajectory:
    """Joint positions as a function of time: rest, then synchronised trapezoidal moves."""

    def __init__(self, q0: np.ndarray, t0: float = 0.0) -> None:
        self._segments = [_Segment(t0, 0.0, np.asarray(q0, float).copy(), np.asarray(q0, float).copy(), 1.0, 1.0)]

    def q_at(self, t: float) -> np.ndarray:
        """Joint vector (6,) at time ``t`` (s)."""
        seg = self._segments[-1]
        for s in reversed(self._segments):
            if s.t0 <= t:
                seg = s
                break
        dist = float(np.max(np.abs(seg.q1 - seg.q0)))
        f = _trapezoid_fraction(t - seg.t0, seg.duration, seg.speed, seg.accel, dist)
        return seg.q0 + f * (seg.q1 - seg.q0)

    def end_time(self) -> float:
        """Time (s) at which the last move ends."""
        s = self._segments[-1]
        return s.t0 + s.duration

    def move(self, t: float, target: np.ndarray, speed: float, accel: float) -> float:
        """Start a move at time ``t`` from wherever the robot is then; returns its duration (s)."""
        q_now = self.q_at(t)
        target = np.asarray(target, float)
        dist = float(np.max(np.abs(target - q_now)))
        duration = trapezoid_duration(dist, speed, accel)
        self._truncate(t)
        self._segments.append(_Segment(t, duration, q_now, target.copy(), speed, accel))
        return duration

    def hold(self, t: float) -> None:
        """Stop at time ``t``: the robot stays where it is then."""
        q_now = self.q_at(t)
        self._truncate(t)
        self._segments.append(_Segment(t, 0.0, q_now, q_now.copy(), 1.0, 1.0))

    def _truncate(self, t: float) -> None:
        self._segments = [s for s in self._segments if s.t0 <= t] or self._segments[:1]
        self._segments = self._segments[-4:]


def floor_plane(z: float = -0.6, size: float = 4.0, material: Material = MATERIALS["grey_plastic"]) -> Part:
    """A floor/table slab whose top surface is at world height ``z`` (m)."""
    return Part("floor", Box((size, size, 0.02)), translate(0, 0, z - 0.01), material, WORLD, False)


class SimWorld:
    """Robot + mount + end effector + external objects + optional environment.

    Parameters
    ----------
    q0:
        Initial joint vector (rad).
    mount:
        Sensor mount (default: forearm, looking toward the wrist).
    finish:
        Robot tube finish, ``"taped"`` (paper) or ``"bare"``.
    end_effector:
        Include the default box end effector.
    objects:
        External objects.
    environment:
        Extra static parts (e.g. :func:`floor_plane`), counted as external (not robot).
    crosstalk:
        ``"bare"`` sensor (default) or ``"cover"`` window in front of it: sets the crosstalk
        ("distance-zero") peak, :data:`tofprox.sim.electronics.CROSSTALK_COUNTS`. Why the
        default is bare for the robot too: the paper does not say its sensor had a cover; its
        group's own TMF8820 captures (LCSPCData, planar set) are bare boards; and a cover peak
        does not reproduce the paper's "no bin trimming" FPR 0.706 here either (full eval:
        0.102 = base; the peak is pose independent, so the additive calibration removes its
        power-up change exactly), while its IRF tail over bins 15–25 raised the distance MAE
        from 2.3 to 4.3 cm. Use ``"cover"`` for a sensor behind a window or tape.
    """

    def __init__(self, q0=HOME_Q, mount: SensorMount = SensorMount(), finish: str = "taped",
                 end_effector: bool = True, objects=(), environment=(), robot: bool = True,
                 crosstalk: str = "bare") -> None:
        if crosstalk not in ("bare", "cover"):
            raise ValueError(f"unknown crosstalk setup {crosstalk!r}; use 'bare' or 'cover'")
        self.crosstalk = crosstalk
        self.mount = mount
        self.finish = finish
        self.robot_parts: list[Part] = ((ur5_parts(finish) + (end_effector_parts() if end_effector else []))
                                        if robot else [])
        self.environment: list[Part] = list(environment)
        self._objects: list[SceneObject] = list(objects)
        self.trajectory = Trajectory(np.asarray(q0, float))
        self.version = 0

    @property
    def objects(self) -> tuple[SceneObject, ...]:
        return tuple(self._objects)

    def set_objects(self, objects) -> None:
        """Replace the external objects."""
        self._objects = list(objects)
        self.version += 1

    def add_object(self, obj: SceneObject) -> None:
        """Add an external object."""
        self._objects.append(obj)
        self.version += 1

    def clear_objects(self) -> None:
        """Remove all external objects."""
        self.set_objects([])

    def q_at(self, t: float) -> np.ndarray:
        """Joint vector (rad) at simulated time ``t`` (s)."""
        return self.trajectory.q_at(t)

    def parts(self, objects=None) -> list[Part]:
        """All parts to render (robot, end effector, environment, objects or ``objects``)."""
        objs = self._objects if objects is None else list(objects)
        out = list(self.robot_parts) + list(self.environment)
        for obj in objs:
            out.extend(obj.scene_parts())
        return out
