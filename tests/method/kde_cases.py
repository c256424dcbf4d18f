# SPDX-License-Identifier: MIT
"""Histogram-window cases and the brute-force reference for the exact KDE-mode tests.

Imported by tests/method/test_preprocess.py, test_kde_batch.py and test_kde_single.py (the tests
directory is on pytest's pythonpath, see pyproject.toml).
"""

import math

import numpy as np

from tofprox.method import kde_density

SIGMA = 5.0
BINS = np.arange(128)


def brute_force(h, sigma=SIGMA):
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


def realistic(rng, n):
    b = np.arange(80)
    dc = rng.uniform(5, 200, n)
    pk = rng.uniform(15, 60, n)
    amp = 10 ** rng.uniform(3, 5.5, n)
    drop = rng.uniform(0.5, 1.0, n)
    mean = (dc[:, None] * np.where(b[None] < pk[:, None], 1.0, drop[:, None])
            + amp[:, None] * np.exp(-0.5 * ((b[None] - pk[:, None]) / 1.2) ** 2))
    return rng.poisson(mean).astype(float)


def two_plateaus(rng, n):
    gap = rng.uniform(5, 30, (n, 1))
    return np.concatenate([rng.normal(100, 3, (n, 40)), rng.normal(100 + gap, 3, (n, 40))], axis=1)


def benchmark_like(rng, n):
    """tools/bench_method.py frames: Poisson ambient 120, a 6e4 robot peak, 1/4 with a 2e4 object."""
    q = rng.random((n, 3))
    peak = 24 + 3 * np.sin(-math.pi + 11 * math.pi / 12 * q[:, 0]) + 2 * np.cos(q[:, 1]) + q[:, 2]
    mean = (120.0 + 6e4 * np.exp(-0.5 * ((BINS[None] - peak[:, None]) / 1.2) ** 2)
            + 40 * np.exp(-0.5 * ((BINS[None] - 14) / 1.0) ** 2))
    obj = rng.random(n) < 0.25
    mean[obj] += 2e4 * np.exp(-0.5 * ((BINS[None] - rng.uniform(35, 70, obj.sum())[:, None]) / 1.2) ** 2)
    return rng.poisson(mean).astype(float)[:, 1:81]


def calibrated(rng, n):
    """Benchmark-like windows plus a float per-bin calibration offset (h + M_1 - h_ref)."""
    return benchmark_like(rng, n) + rng.normal(0, 4, (n, 80))


def two_close_modes(rng, n):
    """Two tight clusters of equal weight, 11-20 counts apart: nearly equal modes."""
    gap = rng.uniform(11, 20, (n, 1))
    return np.concatenate([rng.normal(50, 1.5, (n, 40)), rng.normal(50 + gap, 1.5, (n, 40))], axis=1)


def wide_spread(rng, n):
    """Values 0..5000 evenly spread, with a dense cluster of 20 on top in half the rows."""
    rows = np.tile(np.linspace(0, 5000, 80), (n, 1))
    rows[: n // 2, :20] = rng.normal(rng.uniform(100, 4900, (n // 2, 1)), 2.0, (n // 2, 20))
    return rows + rng.normal(0, 0.5, rows.shape)


def large_dc(rng, n):
    """DC ~1e5 counts: half narrow (1e5 + benchmark-like rows), half Poisson(~1e5) (sparse)."""
    narrow = benchmark_like(rng, n - n // 2) + rng.uniform(5e4, 1.5e5, (n - n // 2, 1))
    return np.concatenate([narrow, rng.poisson(rng.uniform(5e4, 1.5e5, (n // 2, 1)), (n // 2, 80))])


def mixtures(rng, n):
    """Random mixtures of 2-4 clusters (widths 0.5-8 counts): many near-ties and flat tops."""
    out = np.empty((n, 80))
    for i in range(n):
        k = rng.integers(2, 5)
        sizes = rng.multinomial(80, np.ones(k) / k)
        centres = rng.uniform(0, 60, k)
        widths = rng.uniform(0.5, 8, k)
        out[i] = np.concatenate([rng.normal(c, w, m) for c, w, m in zip(centres, widths, sizes)])
    return out
