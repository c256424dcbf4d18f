# SPDX-License-Identifier: MIT
"""SimRobot: the simulated UR5 implementing :class:`tofprox.interfaces.Robot`.

Moves are synchronised trapezoidal profiles written into the shared world's trajectory;
``move_to`` advances the SimClock to the end of the move (blocking in simulated time),
``start_move`` returns at once so that frames captured meanwhile see the arm moving.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from tofprox.errors import RobotError
from tofprox.interfaces import JointState
from tofprox.sim.clock import SimClock
from tofprox.sim.world import SimWorld

__all__ = ["SimRobot"]

_HW_LIMIT = 2 * np.pi


class SimRobot:
    """A simulated UR5.

    Parameters
    ----------
    world, clock:
        Shared world and clock.
    envelope:
        None, or an object with ``q_min``/``q_max`` (6 rad each) and optionally
        ``max_speed``/``max_accel`` (e.g. :class:`tofprox.sweep.Envelope`); targets and
        motion parameters outside it are refused with :class:`RobotError` before moving.
    """

    def __init__(self, world: SimWorld, clock: SimClock, envelope=None) -> None:
        self.world = world
        self.clock = clock
        self.envelope = envelope

    def joint_state(self) -> JointState:
        """Joint state now (SimClock time)."""
        t = self.clock.now()
        return JointState(t=t, q=self.world.q_at(t).copy())

    def _check(self, q: np.ndarray, speed: float, accel: float) -> None:
        if q.shape != (6,) or not np.all(np.isfinite(q)):
            raise RobotError(f"target must be 6 finite joint angles (rad), got {q!r}")
        if not (speed > 0 and accel > 0):
            raise RobotError(f"speed and accel must be > 0, got {speed} rad/s, {accel} rad/s²")
        if np.any(np.abs(q) > _HW_LIMIT):
            raise RobotError(f"target {np.round(q, 4).tolist()} exceeds the UR5's ±2π joint limits")
        env = self.envelope
        if env is None:
            return
        lo, hi = np.asarray(env.q_min, float), np.asarray(env.q_max, float)
        bad = [f"q{j + 1}={np.degrees(x):.2f}° outside [{np.degrees(a):.2f}°, {np.degrees(b):.2f}°]"
               for j, (x, a, b) in enumerate(zip(q, lo, hi)) if not (a - 1e-9 <= x <= b + 1e-9)]
        if bad:
            raise RobotError(f"target outside the envelope: {'; '.join(bad)}",
                             "choose a target inside the envelope or widen the envelope")
        max_speed = getattr(env, "max_speed", None)
        max_accel = getattr(env, "max_accel", None)
        if max_speed is not None and speed > max_speed + 1e-12:
            raise RobotError(f"speed {speed} rad/s exceeds the envelope's {max_speed} rad/s")
        if max_accel is not None and accel > max_accel + 1e-12:
            raise RobotError(f"accel {accel} rad/s² exceeds the envelope's {max_accel} rad/s²")

    def start_move(self, q: Sequence[float], speed: float, accel: float) -> float:
        """Start a move now without waiting; returns its duration (s)."""
        target = np.asarray(q, dtype=float)
        self._check(target, speed, accel)
        return self.world.trajectory.move(self.clock.now(), target, speed, accel)

    def move_to(self, q: Sequence[float], speed: float, accel: float) -> None:
        """Move to ``q`` (rad) with a trapezoidal profile; advances the SimClock to the end."""
        duration = self.start_move(q, speed, accel)
        self.clock.sleep(duration)

    def is_moving(self) -> bool:
        """Whether a move is still in progress at the current SimClock time."""
        return self.clock.now() < self.world.trajectory.end_time()

    def stop(self) -> None:
        """Stop at once where the arm is now."""
        self.world.trajectory.hold(self.clock.now())
