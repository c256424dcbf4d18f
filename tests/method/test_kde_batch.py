# SPDX-License-Identifier: MIT
"""The batched exact KDE mode (tofprox.method._kde_batch) against brute force and _mode_sorted."""

import math

import numpy as np
import pytest

from tofprox.method._kde_batch import kde_mode_sorted
from tofprox.method._kde_robust import mode_sorted as _mode_sorted
from tofprox.method._preprocess import kde_density

SIGMA = 5.0
BINS = np.arange(128)


def _brute_force(h, sigma=SIGMA):
    """Global search: every 0.25 count over [min h, max h], then 0.001 around the 5 best.

    tests/method/test_preprocess.py's reference; here the coarse densities skip values more than
    12σ from a block of coarse points (each changes f by < exp(-72)), so that rows spanning
    1e5 counts stay fast.
    """
    h = np.sort(h)
    coarse = np.arange(h[0], h[-1] + 0.25, 0.25)
    f = np.empty(coarse.size)
    for start in range(0, coarse.size, 256):
        block = coarse[start:start + 256]
        i0, i1 = np.searchsorted(h, [block[0] - 12 * sigma, block[-1] + 12 * sigma])
        f[start:start + 256] = kde_density(block, h[i0:i1], sigma) if i1 > i0 else 0.0
    best_x, best_f = None, -np.inf
    for x0 in coarse[np.argsort(f)[-5:]]:
        xs = np.arange(x0 - 0.5, x0 + 0.5, 0.001)
        ff = kde_density(xs, h, sigma)
        if ff.max() > best_f:
            best_x, best_f = xs[np.argmax(ff)], ff.max()
    return best_x, best_f


def _realistic(rng, n):
    b = np.arange(80)
    dc = rng.uniform(5, 200, n)
    pk = rng.uniform(15, 60, n)
    amp = 10 ** rng.uniform(3, 5.5, n)
    drop = rng.uniform(0.5, 1.0, n)
    mean = (dc[:, None] * np.where(b[None] < pk[:, None], 1.0, drop[:, None])
            + amp[:, None] * np.exp(-0.5 * ((b[None] - pk[:, None]) / 1.2) ** 2))
    return rng.poisson(mean).astype(float)


def _two_plateaus(rng, n):
    gap = rng.uniform(5, 30, (n, 1))
    return np.concatenate([rng.normal(100, 3, (n, 40)), rng.normal(100 + gap, 3, (n, 40))], axis=1)


def _benchmark_like(rng, n):
    """tools/bench_method.py frames: Poisson ambient 120, a 6e4 robot peak, 1/4 with a 2e4 object."""
    q = rng.random((n, 3))
    peak = 24 + 3 * np.sin(-math.pi + 11 * math.pi / 12 * q[:, 0]) + 2 * np.cos(q[:, 1]) + q[:, 2]
    mean = (120.0 + 6e4 * np.exp(-0.5 * ((BINS[None] - peak[:, None]) / 1.2) ** 2)
            + 40 * np.exp(-0.5 * ((BINS[None] - 14) / 1.0) ** 2))
    obj = rng.random(n) < 0.25
    mean[obj] += 2e4 * np.exp(-0.5 * ((BINS[None] - rng.uniform(35, 70, obj.sum())[:, None]) / 1.2) ** 2)
    return rng.poisson(mean).astype(float)[:, 1:81]


def _calibrated(rng, n):
    """Benchmark-like windows plus a float per-bin calibration offset (h + M_1 - h_ref)."""
    return _benchmark_like(rng, n) + rng.normal(0, 4, (n, 80))


def _two_close_modes(rng, n):
    """Two tight clusters of equal weight, 11-20 counts apart: nearly equal modes."""
    gap = rng.uniform(11, 20, (n, 1))
    return np.concatenate([rng.normal(50, 1.5, (n, 40)), rng.normal(50 + gap, 1.5, (n, 40))], axis=1)


def _wide_spread(rng, n):
    """Values 0..5000 evenly spread, with a dense cluster of 20 on top in half the rows."""
    rows = np.tile(np.linspace(0, 5000, 80), (n, 1))
    rows[: n // 2, :20] = rng.normal(rng.uniform(100, 4900, (n // 2, 1)), 2.0, (n // 2, 20))
    return rows + rng.normal(0, 0.5, rows.shape)


def _large_dc(rng, n):
    """DC ~1e5 counts: half narrow (1e5 + benchmark-like rows), half Poisson(~1e5) (sparse)."""
    narrow = _benchmark_like(rng, n - n // 2) + rng.uniform(5e4, 1.5e5, (n - n // 2, 1))
    return np.concatenate([narrow, rng.poisson(rng.uniform(5e4, 1.5e5, (n // 2, 1)), (n // 2, 80))])


def _mixtures(rng, n):
    """Random mixtures of 2-4 clusters (widths 0.5-8 counts): many near-ties and flat tops."""
    out = np.empty((n, 80))
    for i in range(n):
        k = rng.integers(2, 5)
        sizes = rng.multinomial(80, np.ones(k) / k)
        centres = rng.uniform(0, 60, k)
        widths = rng.uniform(0.5, 8, k)
        out[i] = np.concatenate([rng.normal(c, w, m) for c, w, m in zip(centres, widths, sizes)])
    return out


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


def test_agrees_with_mode_sorted_on_benchmark_like_rows():
    H = np.sort(np.concatenate([_benchmark_like(np.random.default_rng(3), 3000),
                                _calibrated(np.random.default_rng(4), 1000)]), axis=1)
    ours = kde_mode_sorted(H, SIGMA)
    ref = _mode_sorted(H, SIGMA)
    f_ours = kde_density(ours[:, None], H, SIGMA)[:, 0]
    f_ref = kde_density(ref[:, None], H, SIGMA)[:, 0]
    assert (f_ours >= f_ref * (1 - 1e-6)).all()
    assert np.abs(f_ours / f_ref - 1).max() < 1e-6


def test_other_sigma_matches_brute_force():
    H = _two_plateaus(np.random.default_rng(8), 30) * 0.4
    modes = kde_mode_sorted(np.sort(H, axis=1), 2.0)
    for h, m in zip(H, modes):
        _, f_ref = _brute_force(h, 2.0)
        assert kde_density(np.array([m]), h, 2.0)[0] >= f_ref * (1 - 1e-6)


@pytest.mark.parametrize("make", [_two_plateaus, _two_close_modes, _mixtures, _benchmark_like])
def test_fast_path_resolves_hard_rows_itself(make, monkeypatch):
    """The general path (_kde_robust.mode_sorted) takes over < 2% of the rows, and the rest are exact."""
    import tofprox.method._kde_robust as robust

    handed_over = []

    def spy(v, sigma):
        handed_over.append(len(v))
        return np.array([np.nan] * len(v))      # rows it would decide show up as failures below

    monkeypatch.setattr(robust, "mode_sorted", spy)
    H = np.sort(make(np.random.default_rng(5), 400), axis=1)
    modes = kde_mode_sorted(H, SIGMA)
    assert sum(handed_over) < 0.02 * len(H)
    fast = np.isfinite(modes)
    _assert_exact(H[fast][:150], modes[fast][:150])


def test_bad_shapes_and_sigma_are_refused():
    from tofprox.method import InvalidInputError
    with pytest.raises(InvalidInputError, match="n >= 1"):
        kde_mode_sorted(np.zeros(3), SIGMA)
    with pytest.raises(InvalidInputError, match="n >= 1"):
        kde_mode_sorted(np.zeros((2, 0)), SIGMA)
    with pytest.raises(InvalidInputError, match="positive"):
        kde_mode_sorted(np.zeros((2, 3)), 0.0)
