# SPDX-License-Identifier: MIT
"""Scenario generation (seeded, inside the reference range) and the metrics."""

import numpy as np
import pytest

from tofprox.evaluate.config import config_from_dict
from tofprox.evaluate.metrics import binned_rate, mean_abs_error, rate, wilson_interval
from tofprox.evaluate.scenarios import (fov_captures, grid_axes, grid_poses, robot_only,
                                        tpr_captures)


@pytest.fixture(scope="module")
def cfg():
    return config_from_dict({})


def test_grid_matches_paper(cfg):
    q = grid_poses(cfg)
    assert q.shape == (2304, 6)
    assert np.allclose(q[:, 3].min(), -np.pi) and np.allclose(q[:, 3].max(), -np.pi / 12)
    assert np.allclose(q[:, 4].max(), 5 * np.pi / 12) and np.allclose(q[:, 5].max(), 5 * np.pi / 12)
    assert np.allclose(q[0, :3], np.radians([0, -90, 90]))
    sub = grid_poses(cfg, 2)
    assert len(sub) == 6 * 8 * 6
    full_idx = np.arange(2304).reshape(12, 16, 12)[::2, ::2, ::2].ravel()
    assert np.array_equal(sub, q[full_idx]), "subsampled grid = every 2nd value of the full grid"


def test_random_poses_seeded_and_in_range(cfg):
    a, b = robot_only(cfg, 500, "x"), robot_only(cfg, 500, "x")
    c = robot_only(cfg, 500, "y")
    assert np.array_equal(a.q, b.q) and not np.array_equal(a.q, c.q)
    axes = grid_axes(cfg)
    for j, ax in zip([3, 4, 5], axes):
        assert a.q[:, j].min() >= ax[0] and a.q[:, j].max() <= ax[-1]
    other = config_from_dict({"run": {"seed": 1}})
    assert not np.array_equal(robot_only(other, 500, "x").q, a.q)


def test_tpr_captures_balanced(cfg):
    s = tpr_captures(cfg)
    assert len(s) == 275 and s.has_object.all()
    labels = [f"{k}{p}" for k, p in zip(s.kind, s.proximity_m)]
    counts = np.unique(labels, return_counts=True)[1]
    assert len(counts) == 11 and counts.max() - counts.min() <= 1
    assert s.distance_m.min() >= 0.01 and s.distance_m.max() <= 0.28
    assert set(np.round(s.proximity_m[s.kind == "finger"] * 100, 6)) == {0.0}


def test_fov_cells(cfg):
    s = fov_captures(cfg)
    assert len(s) == 2 * 9 * 5 * 5
    assert set(np.round(s.proximity_m * 100, 6)) == {0, 2, 4, 6, 8}


def test_rate_and_interval():
    r = rate(np.array([1, 0, 1, 1], dtype=bool))
    assert (r["k"], r["n"], r["rate"]) == (3, 4, 0.75)
    assert r["lo"] < 0.75 < r["hi"]
    assert np.isnan(rate(np.zeros(0, bool))["rate"])
    lo, hi = wilson_interval(0, 1000)
    assert lo == 0 and 0 < hi < 0.01


def test_binned_rate_and_mae():
    v = np.array([1.0, 2.0, 4.5, 6.0, 9.0])
    d = np.array([True, False, True, True, False])
    rates = binned_rate(v, d, np.array([0.0, 3.0, 6.0, 9.0]))
    assert [(r["k"], r["n"]) for r in rates] == [(1, 2), (1, 1), (1, 2)]
    m = mean_abs_error(np.array([1.0, np.nan, 3.0]), np.array([2.0, 5.0, 3.0]))
    assert m == {"mae": 0.5, "median": 0.5, "bias": -0.5, "n": 2}


@pytest.mark.parametrize("k, n", [(0, 1000), (3, 4), (27, 48), (48, 48), (1, 275)])
def test_wilson_interval_matches_scipy(k, n):
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    # scipy uses the exact normal quantile (1.95996...), the metric the paper's 1.96.
    assert lo == pytest.approx(ci.low, abs=2e-4) and hi == pytest.approx(ci.high, abs=2e-4)


def test_binned_rate_leaves_out_values_outside_the_edges_and_empty_mae_is_nan():
    v = np.array([-0.5, 0.0, 2.9, 3.0, 9.0, 9.5])
    d = np.array([True, True, False, True, True, True])
    rates = binned_rate(v, d, np.array([0.0, 3.0, 6.0, 9.0]))
    assert [(r["k"], r["n"]) for r in rates] == [(1, 2), (1, 1), (1, 1)]  # -0.5 and 9.5 dropped
    empty = binned_rate(v, d, np.array([20.0, 30.0]))[0]
    assert empty["n"] == 0 and np.isnan(empty["rate"]) and np.isnan(empty["lo"])
    m = mean_abs_error(np.array([np.nan, np.nan]), np.array([1.0, 2.0]))
    assert m["n"] == 0 and np.isnan(m["mae"])
