# SPDX-License-Identifier: MIT
"""KDE-mode ambient estimate and normalisation."""

import numpy as np
import pytest

from tofprox.method import InvalidInputError, kde_density, kde_mode, remove_ambient
from tofprox.method._preprocess import kde_mode_1d

import kde_cases
from kde_cases import brute_force as _brute_force, realistic as _realistic, two_plateaus as _two_plateaus


def _batch(H):
    return kde_mode(H, 5.0)


def _one_by_one(H):
    return np.array([kde_mode_1d(h, 5.0) for h in H])


@pytest.mark.parametrize("mode_fn", [_batch, _one_by_one])
@pytest.mark.parametrize("make", [_realistic, _two_plateaus])
def test_kde_mode_matches_brute_force_grid_search(make, mode_fn):
    rng = np.random.default_rng(11)
    H = make(rng, 30)
    modes = mode_fn(H)
    for h, m in zip(H, modes):
        x_ref, f_ref = _brute_force(h)
        f_ours = kde_density(np.array([m]), h, 5.0)[0]
        assert f_ours >= f_ref * (1 - 1e-6), (h.tolist(), m, x_ref)
        # Where the maximum is well defined, the location agrees too.
        assert abs(m - x_ref) < 0.02 or f_ours >= f_ref * (1 - 1e-7)


@pytest.mark.parametrize("make, rows", [(kde_cases.benchmark_like, 60), (kde_cases.calibrated, 60),
                                        (kde_cases.two_close_modes, 80), (kde_cases.mixtures, 150),
                                        (kde_cases.large_dc, 20), (kde_cases.wide_spread, 6)])
def test_single_frame_kde_mode_matches_brute_force_on_hard_cases(make, rows):
    """The single-frame search (its own code, not the batch's) on ties, flat tops, wide spreads."""
    for h in make(np.random.default_rng(23), rows):
        x_ref, f_ref = _brute_force(h)
        m = kde_mode_1d(h, 5.0)
        assert kde_density(np.array([m]), h, 5.0)[0] >= f_ref * (1 - 1e-6), (h.tolist(), m, x_ref)


def test_kde_mode_single_and_batch_agree_and_ignore_peaks():
    h = np.array([10, 10, 11, 9, 500, 10, 12000, 10.0])
    assert kde_mode(h) == pytest.approx(10.0, abs=0.01)
    assert kde_mode(h[None])[0] == pytest.approx(kde_mode(h), abs=1e-9)


def test_kde_mode_is_not_mean_shift_from_the_median():
    # 30 bins on a low plateau, 50 spread high: median sits in the spread, the densest value is low.
    rng = np.random.default_rng(5)
    h = np.concatenate([np.full(30, 50.0) + rng.normal(0, 0.5, 30), np.linspace(80, 400, 50)])
    assert kde_mode(h) == pytest.approx(_brute_force(h)[0], abs=0.02)
    assert abs(kde_mode(h) - 50.0) < 1.0


def test_remove_ambient_normalises_to_unit_l1():
    rng = np.random.default_rng(6)
    H = _realistic(rng, 20)
    X, offset, l1 = remove_ambient(H, 5.0)
    np.testing.assert_allclose(np.abs(X).sum(axis=1), 1.0)
    np.testing.assert_allclose(X * l1[:, None] + offset[:, None], H)


def test_flat_histogram_is_refused():
    with pytest.raises(InvalidInputError, match="flat"):
        remove_ambient(np.full((2, 80), 7.0))


def test_kde_mode_rejects_non_finite_counts():
    with pytest.raises(InvalidInputError, match="NaN or infinite"):
        kde_mode([1.0, np.nan, 3.0])
    with pytest.raises(InvalidInputError, match="NaN or infinite"):
        kde_mode(np.array([[1.0, 2.0], [np.inf, 3.0]]))


def test_kde_mode_rejects_bad_shapes():
    with pytest.raises(InvalidInputError):
        kde_mode(np.zeros((2, 3, 4)))
