# SPDX-License-Identifier: MIT
"""The batched exact KDE mode (tofprox.method._kde_batch) against brute force and the one-frame search."""

import numpy as np
import pytest

from tofprox.method._kde_batch import kde_mode_sorted
from tofprox.method._kde_single import kde_mode_1d
from tofprox.method._preprocess import kde_density

from kde_cases import (SIGMA, benchmark_like as _benchmark_like, brute_force as _brute_force,
                       calibrated as _calibrated, large_dc as _large_dc, mixtures as _mixtures,
                       realistic as _realistic, two_close_modes as _two_close_modes,
                       two_plateaus as _two_plateaus, wide_spread as _wide_spread)


def _assert_exact(H, modes):
    for h, m in zip(H, modes):
        x_ref, f_ref = _brute_force(h)
        f_ours = kde_density(np.array([m]), h, SIGMA)[0]
        assert f_ours >= f_ref * (1 - 1e-6), (h.tolist(), m, x_ref, f_ours / f_ref - 1)


@pytest.mark.parametrize("make, rows", [(_realistic, 100), (_two_plateaus, 300), (_benchmark_like, 100),
                                        (_calibrated, 100), (_two_close_modes, 150), (_wide_spread, 10),
                                        (_large_dc, 40), (_mixtures, 300)])
def test_matches_brute_force(make, rows):
    H = make(np.random.default_rng(21), rows)
    V = np.sort(H, axis=1)
    _assert_exact(H, kde_mode_sorted(V, SIGMA))


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_tiny_rows(n):
    rng = np.random.default_rng(n)
    H = np.concatenate([rng.uniform(0, 40, (20, n)), rng.integers(0, 3, (20, n)) * 4.0 + 10.0])
    _assert_exact(H, kde_mode_sorted(np.sort(H, axis=1), SIGMA))


def test_single_value_and_all_equal_rows_return_that_value():
    np.testing.assert_allclose(kde_mode_sorted(np.array([[7.25]]), SIGMA), [7.25], atol=1e-6)
    H = np.array([[120.0] * 80, [1e5] * 80, [0.0] * 80])
    np.testing.assert_allclose(kde_mode_sorted(H, SIGMA), H[:, 0], atol=1e-6)


def test_two_equal_clusters_pick_one_of_them():
    h = np.array([[10.0] * 40 + [60.0] * 40])
    assert abs(kde_mode_sorted(h, SIGMA)[0] - 10.0) < 1e-3 or abs(kde_mode_sorted(h, SIGMA)[0] - 60.0) < 1e-3


def test_agrees_with_the_one_frame_search_on_benchmark_like_rows():
    H = np.sort(np.concatenate([_benchmark_like(np.random.default_rng(3), 3000),
                                _calibrated(np.random.default_rng(4), 1000)]), axis=1)
    ours = kde_mode_sorted(H, SIGMA)
    ref = np.array([kde_mode_1d(h, SIGMA) for h in H])
    f_ours = kde_density(ours[:, None], H, SIGMA)[:, 0]
    f_ref = kde_density(ref[:, None], H, SIGMA)[:, 0]
    assert np.abs(f_ours / f_ref - 1).max() < 1e-6


def test_other_sigma_matches_brute_force():
    H = _two_plateaus(np.random.default_rng(8), 30) * 0.4
    modes = kde_mode_sorted(np.sort(H, axis=1), 2.0)
    for h, m in zip(H, modes):
        _, f_ref = _brute_force(h, 2.0)
        assert kde_density(np.array([m]), h, 2.0)[0] >= f_ref * (1 - 1e-6)


@pytest.mark.parametrize("make", [_two_plateaus, _two_close_modes, _mixtures, _benchmark_like])
def test_fast_path_resolves_hard_rows_itself(make, monkeypatch):
    """The general one-row search (kde_mode_1d) takes over < 2% of the rows, the rest are exact."""
    import tofprox.method._kde_single as single

    handed_over = []

    def spy(v, sigma):
        handed_over.append(1)
        return np.nan                           # rows it would decide show up as failures below

    monkeypatch.setattr(single, "kde_mode_1d", spy)
    H = np.sort(make(np.random.default_rng(5), 400), axis=1)
    modes = kde_mode_sorted(H, SIGMA)
    assert sum(handed_over) < 0.02 * len(H)
    fast = np.isfinite(modes)
    _assert_exact(H[fast][:150], modes[fast][:150])


def test_sparse_rows_go_to_the_one_frame_search_and_stay_exact():
    # Values spread over ~1e4 counts (> 200 nodes of the recurrence grid): handed over whole.
    rng = np.random.default_rng(6)
    H = np.sort(np.concatenate([rng.uniform(0, 1e4, (20, 70)), rng.normal(5e3, 2.0, (20, 10))], axis=1), axis=1)
    _assert_exact(H, kde_mode_sorted(H, SIGMA))


def test_bad_shapes_and_sigma_are_refused():
    from tofprox.method import InvalidInputError
    with pytest.raises(InvalidInputError, match="n >= 1"):
        kde_mode_sorted(np.zeros(3), SIGMA)
    with pytest.raises(InvalidInputError, match="n >= 1"):
        kde_mode_sorted(np.zeros((2, 0)), SIGMA)
    with pytest.raises(InvalidInputError, match="positive"):
        kde_mode_sorted(np.zeros((2, 3)), 0.0)
