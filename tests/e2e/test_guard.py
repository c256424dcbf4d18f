# SPDX-License-Identifier: MIT
"""Envelope guard: a sweep that would leave the envelope is refused before any motion."""

import numpy as np
import pytest

from tofprox.backends import open_backends
from tofprox.cli import main
from tofprox.errors import RobotError
from tofprox.store import CaptureStore
from tofprox.sweep import Envelope, Grid, SweepSettings, make_plan, run_sweep


class SpyRobot:
    def __init__(self, inner):
        self.inner = inner
        self.moves = []

    def joint_state(self):
        return self.inner.joint_state()

    def move_to(self, q, speed, accel):
        self.moves.append(np.asarray(q))
        self.inner.move_to(q, speed, accel)

    def stop(self):
        self.inner.stop()


def test_cli_refuses_before_connecting(tmp_path, small_config, capsys):
    # q4 up to 0°, but the envelope stops at -10°
    cfg = small_config(start=(-120, -60, -30), stop=(0, 0, 30), step=(30, 30, 30))
    out = tmp_path / "x.sqlite"
    assert main(["sweep", "--config", str(cfg), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "outside the envelope" in err and "nothing was moved" in err
    assert not out.exists()
    assert main(["sweep", "--config", str(cfg), "--dry-run"]) == 1


def test_run_sweep_never_moves_when_one_target_is_outside(tmp_path):
    env = Envelope(q_min=(-0.2, -1.8, 1.3, -3.2, -2.7, -1.7), q_max=(0.2, -1.3, 1.8, -0.2, 1.4, 1.4),
                   max_speed=3.0, max_accel=6.0)
    base = (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 4, 0.0)
    grid = Grid.from_range([5], [0.0], [1.5], [0.5], base)  # last target q6 = 1.5 > 1.4
    plan = make_plan(grid, env, SweepSettings(n_frames=2, speed=1.0, accel=1.0))
    b = open_backends("sim", "sim", envelope=env)
    robot = SpyRobot(b.robot)
    store = CaptureStore.create(tmp_path / "s.sqlite", {
        "grid": grid.to_meta(), "sensor_id": 1, "boot_counter": b.sensor.hello().boot_counter,
        "firmware_version": "sim", "protocol_version": "1.0", "n_frames": 2})
    q_before = b.robot.joint_state().q.copy()
    t_before = b.clock.now()
    with pytest.raises(RobotError, match="outside the envelope"):
        run_sweep(plan, robot, b.sensor, store, b.clock, progress=False)
    assert robot.moves == []
    np.testing.assert_array_equal(b.robot.joint_state().q, q_before)
    assert b.clock.now() == t_before and len(store) == 0
