# SPDX-License-Identifier: MIT
"""Sweep planning: the paper's grid, serpentine order, envelope guard, estimate."""

import math

import numpy as np
import pytest

from tofprox.errors import RobotError
from tofprox.sweep import Envelope, Grid, SweepSettings, check_plan, make_plan, move_time, serpentine

PI = math.pi
BASE = (0.0, -PI / 2, 0.0, 0.0, 0.0, 0.0)
WIDE = Envelope(q_min=(-2 * PI,) * 6, q_max=(2 * PI,) * 6, max_speed=1.0, max_accel=1.0)


def paper_grid():
    return Grid.from_range([3, 4, 5], [-PI, -5 * PI / 6, -PI / 2], [-PI / 12, 5 * PI / 12, 5 * PI / 12],
                           [PI / 12] * 3, BASE)


def test_paper_grid_has_2304_poses_and_pose0_is_start():
    g = paper_grid()
    assert g.count == (12, 16, 12) and g.n_poses == 2304
    np.testing.assert_allclose(g.q_of(0)[3:], [-PI, -5 * PI / 6, -PI / 2])
    np.testing.assert_allclose(g.q_of(2303)[3:], [-PI / 12, 5 * PI / 12, 5 * PI / 12])


def test_serpentine_visits_each_once_with_single_steps():
    order = serpentine((3, 4, 5))
    assert len(set(order)) == 60 == len(order)
    for a, b in zip(order, order[1:]):
        d = np.abs(np.subtract(a, b))
        assert d.sum() == 1, (a, b)
    plan = make_plan(paper_grid(), WIDE, SweepSettings())
    assert plan.order[0] == 0 and sorted(plan.order) == list(range(2304))
    qs = np.stack([plan.grid.q_of(i) for i in plan.order])
    assert np.max(np.abs(np.diff(qs, axis=0))) == pytest.approx(PI / 12)


def test_bad_range_refused():
    with pytest.raises(Exception, match="whole number"):
        Grid.from_range([3], [0.0], [1.0], [0.3], BASE)


def test_envelope_guard_refuses_whole_plan():
    env = Envelope(q_min=(-PI,) * 6, q_max=(0.0,) + (PI,) * 5, max_speed=1.0, max_accel=1.0)
    g = Grid.from_range([0], [-0.5], [0.5], [0.25], BASE)  # q1 up to +0.5 > 0
    with pytest.raises(RobotError, match="2 sweep targets lie outside") as exc:
        check_plan(make_plan(g, env, SweepSettings()))
    assert "nothing was moved" in str(exc.value)
    with pytest.raises(RobotError, match="speed"):
        check_plan(make_plan(paper_grid(), WIDE, SweepSettings(speed=2.0)))
    g_ok = Grid.from_range([0], [-0.5], [0.0], [0.25], BASE)
    with pytest.raises(RobotError, match="current position"):
        check_plan(make_plan(g_ok, env, SweepSettings()), current_q=[1.0, 0, 0, 0, 0, 0])


def test_estimate_matches_paper_order_of_magnitude():
    plan = make_plan(paper_grid(), WIDE, SweepSettings(speed=0.5, accel=0.5, settle_s=0.5))
    est = plan.estimate_s()
    # 2304 × (0.5 s settle + 51 frames / 3.5 FPS + one π/12 move) ≈ 10 h (the paper: ~10 h)
    assert 9 * 3600 < est < 12 * 3600
    assert "2304 poses" in plan.describe()


def test_move_time_profiles():
    assert move_time(0, 1, 1) == 0
    assert move_time(4.0, 1.0, 1.0) == pytest.approx(5.0)  # 4/1 + 1/1
    assert move_time(0.25, 1.0, 1.0) == pytest.approx(1.0)  # triangular 2*sqrt(.25)
