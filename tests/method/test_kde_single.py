# SPDX-License-Identifier: MIT
"""Single-frame KDE mode (_kde_single.kde_mode_1d): every branch of the search against an exact
maximiser (a brute-force grid, then Newton steps on the exact derivative)."""

import numpy as np
import pytest

from tofprox.method import kde_density, kde_mode
from tofprox.method._kde_single import kde_mode_1d

import kde_cases


def _exact_mode(h, sigma=5.0):
    """The brute force of kde_cases (0.001 count), then 8 Newton steps on the exact f'."""
    h = np.asarray(h, dtype=np.float64)
    x = float(kde_cases.brute_force(h, sigma)[0])
    for _ in range(8):
        dv = h - x
        w = np.exp(-dv * dv / (2 * sigma * sigma))
        curv = w.sum() - (w * dv * dv).sum() / sigma ** 2
        if curv > 0:
            x += (w * dv).sum() / curv
    return x


def _robot_windows(rng, n):
    """80-bin windows like the benchmark's: Poisson ambient ~120, a robot peak, a small bump."""
    b = np.arange(80)
    peak = rng.uniform(20, 30, (n, 1))
    mean = 120.0 + 6e4 * np.exp(-0.5 * ((b - peak) / 1.2) ** 2) + 40 * np.exp(-0.5 * ((b - 13) / 1.0) ** 2)
    obj = rng.random(n) < 0.5
    mean[obj] += 2e4 * np.exp(-0.5 * ((b - rng.uniform(35, 70, (obj.sum(), 1))) / 1.2) ** 2)
    return rng.poisson(mean).astype(np.float64)


def test_position_matches_the_exact_maximiser_on_robot_windows():
    # The polish (exact derivatives up to the 5th) puts the mode within ~1e-8 count; the previous
    # parabola + Newton version was off by up to 2.5e-5.
    rng = np.random.default_rng(21)
    for h in _robot_windows(rng, 40):
        assert kde_mode_1d(h, 5.0) == pytest.approx(_exact_mode(h), abs=1e-6)


def test_wide_windows_use_the_run_scan_and_stay_exact():
    # Many high bins (an object filling a third of the window) make the order-statistic interval
    # wider than 16 sigma: the run scan narrows it.
    rng = np.random.default_rng(22)
    for _ in range(10):
        h = np.concatenate([rng.poisson(100, 50), rng.poisson(rng.uniform(300, 3000), 30)]).astype(float)
        rng.shuffle(h)
        assert kde_mode_1d(h, 5.0) == pytest.approx(_exact_mode(h), abs=1e-6)


def test_far_values_on_both_sides_are_dropped_without_effect():
    rng = np.random.default_rng(23)
    core = rng.normal(500, 4, 60)
    h = np.concatenate([core, [0.0, 1.0, 3.0], [5e3, 7e4, 1e9]])
    assert kde_mode_1d(h, 5.0) == pytest.approx(kde_mode_1d(core, 5.0), abs=1e-7)
    assert kde_mode_1d(h, 5.0) == pytest.approx(_exact_mode(core), abs=1e-6)


def test_two_separated_candidates_take_the_higher_mode():
    # Two clusters ~30 counts apart and nearly equally dense: candidates that are not adjacent
    # grid points (the indexed fine rows), and the higher of the two must win.
    rng = np.random.default_rng(24)
    for gap, extra in ((30.0, 0), (30.0, 1), (45.0, 1)):
        a = rng.normal(100, 1.0, 30)
        b = rng.normal(100 + gap, 1.0, 30 + extra)
        h = np.concatenate([a, b])
        m = kde_mode_1d(h, 5.0)
        assert m == pytest.approx(_exact_mode(h), abs=1e-6)


def test_a_very_wide_spread_is_exact_with_clipped_exponents():
    # The interval is wider than 27 sigma (exponents clipped at -700): same answer.
    rng = np.random.default_rng(25)
    h = np.concatenate([np.linspace(0, 400, 60), rng.normal(230, 2, 12)])
    assert kde_mode_1d(h, 5.0) == pytest.approx(_exact_mode(h), abs=1e-6)


@pytest.mark.parametrize("spread", [1e5, 1e7])
def test_beyond_the_grid_limit_the_search_goes_piece_by_piece_and_stays_exact(spread):
    # Uniformly spread values (the interval is the whole range, > MAX_GRID steps) with a cluster
    # of three far from the ends: the only maximum is at the cluster.
    h = np.linspace(0, spread, 80)
    h[[10, 11]] = h[50] + np.array([0.5, 1.5])
    assert kde_mode_1d(h, 5.0) == pytest.approx(_exact_mode(h[[10, 11, 50]]), abs=1e-6)


@pytest.mark.parametrize("sigma", [1, 2.5, 5.0, 12.0])
def test_other_bandwidths(sigma):
    rng = np.random.default_rng(26)
    for h in _robot_windows(rng, 5):
        assert kde_mode_1d(h, sigma) == pytest.approx(_exact_mode(h, float(sigma)), abs=1e-6)


@pytest.mark.parametrize("h, expected", [([7.0], 7.0), ([3.0, 3.0], 3.0), ([1.0, 3.0], 2.0)])
def test_tiny_windows(h, expected):
    assert kde_mode_1d(np.array(h), 5.0) == pytest.approx(expected, abs=1e-9)


def test_flat_tops():
    # Two values 2 sigma apart: f'' = 0 at the centre, the best fine sample stands.
    assert kde_mode_1d(np.array([0.0, 10.0]), 5.0) == pytest.approx(5.0, abs=1e-9)
    # Slightly more: two symmetric maxima close to a flat top; either is a maximiser.
    h = np.array([0.1, 10.2])
    m = kde_mode_1d(h, 5.0)
    assert kde_density(np.array([m]), h, 5.0)[0] == pytest.approx(kde_density(np.array([_exact_mode(h)]), h, 5.0)[0], rel=1e-12)


@pytest.mark.parametrize("make", [kde_cases.realistic, kde_cases.two_plateaus, kde_cases.benchmark_like,
                                  kde_cases.calibrated, kde_cases.two_close_modes, kde_cases.wide_spread,
                                  kde_cases.large_dc, kde_cases.mixtures])
def test_density_at_the_mode_is_the_brute_force_maximum_on_the_hard_cases(make):
    # 1e-9, a thousand times tighter than test_preprocess.py's bar (measured: never lower at all).
    for h in make(np.random.default_rng(27), 10):
        _, f_ref = kde_cases.brute_force(h)
        f_ours = kde_density(np.array([kde_mode_1d(h, 5.0)]), h, 5.0)[0]
        assert f_ours >= f_ref * (1 - 1e-9), h.tolist()


def test_the_input_is_not_modified():
    h = np.array([5.0, 1.0, 4.0, 2.0, 3.0])
    kde_mode_1d(h, 5.0)
    assert h.tolist() == [5.0, 1.0, 4.0, 2.0, 3.0]
