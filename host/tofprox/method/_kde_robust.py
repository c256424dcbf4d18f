# SPDX-License-Identifier: MIT
"""The robust batch KDE mode: the general path for rows the fast batch search hands back.

:func:`tofprox.method._kde_batch.kde_mode_sorted` returns the rows it cannot certify (sparse or very
widely spread values, or a candidate whose refinement did not converge) to :func:`mode_sorted`,
which is slower (~13 µs per 80-value row) and makes no such assumptions:

1. A lower bound F0 of the maximum density: the density at a few seeds (the median and the centres
   of the densest 1/8, 1/4 and 1/2 of the sorted values).
2. A provable search interval. With r > 0 and eps = exp(-r²/2σ²), every x has
   ``f(x) <= #{i : |h_i - x| < r} + n·eps``, so f(x) >= F0 needs at least
   ``m = ceil(F0 - n·eps)`` values within r of x. The union of all such x is inside
   ``[min_j (h_(j+m-1)) - r, max_j h_(j) + r]`` over the sorted runs j with
   ``h_(j+m-1) - h_(j) < 2r``; the interval is intersected over r = σ, 2σ, 3σ and with
   [min h, max h] (the maximum of a sum of Gaussians lies in the data's hull).
3. A grid over that interval (step σ/2). The three sampled local maxima with the highest parabola-interpolated value each bracket a local
   maximum of f within +-1 step; each bracket is searched by golden section (robust where f is
   flat or convex; six steps), polished by two Newton steps on f', and the highest result (or
   grid point) is the mode.

The density is evaluated in float32 on values shifted to the search interval (far-away bins
contribute exactly 0 either way); the result agrees with a brute-force 0.001-count grid search to
better than 0.01 count (tests/method/test_preprocess.py).
"""

from __future__ import annotations

import numpy as np

__all__ = ["mode_sorted"]

_BATCH_GRID_STEP_SIGMAS = 0.5   # the batch brackets are then resolved by golden section + Newton
_N_REFINE = 3              # coarse local maxima refined per histogram
_NEWTON_ITERS = 2
_GOLDEN_ITERS = 6
_GOLDEN = (5 ** 0.5 - 1) / 2


def _density32(x_rel: np.ndarray, v_rel: np.ndarray, inv2s2: np.float32) -> np.ndarray:
    d = x_rel[:, :, None] - v_rel[:, None, :]
    d *= d
    d *= -inv2s2
    return np.exp(d, out=d).sum(axis=2)


def mode_sorted(v: np.ndarray, sigma: float) -> np.ndarray:
    """Global KDE maximiser of each sorted row of v (N, n), in counts (N,)."""
    rows, n = v.shape
    r_idx = np.arange(rows)
    inv2s2 = 1.0 / (2.0 * sigma * sigma)

    # 1. Lower bound F0 from seeds: the median and the centres of the densest runs.
    seeds = [v[:, n // 2]]
    for m in {max(1, n // 8), max(1, n // 4), max(1, n // 2)}:
        widths = v[:, m - 1:] - v[:, :n - m + 1]
        j = np.argmin(widths, axis=1)
        seeds.append(v[r_idx, j + m // 2])
    seeds = np.stack(seeds, axis=1)
    base = seeds[:, :1]
    f0 = _density32((seeds - base).astype(np.float32), (v - base).astype(np.float32),
                    np.float32(inv2s2)).max(axis=1).astype(np.float64) * (1.0 - 1e-5)

    # 2. Provable search interval [lo, hi] (see module docstring).
    lo = v[:, 0].copy()
    hi = v[:, -1].copy()
    j = np.arange(n)
    for r in (sigma, 2.0 * sigma, 3.0 * sigma):
        eps = np.exp(-r * r * inv2s2)
        m = np.clip(np.ceil(f0 - n * eps - 1e-6), 1, n).astype(np.intp)
        top = j[None, :] + m[:, None] - 1
        ok = top <= n - 1
        v_top = np.take_along_axis(v, np.minimum(top, n - 1), axis=1)
        ok &= (v_top - v) <= 2.0 * r
        lo_r = np.where(ok, v_top - r, np.inf).min(axis=1)
        hi_r = np.where(ok, v + r, -np.inf).max(axis=1)
        found = ok.any(axis=1)
        lo = np.where(found, np.maximum(lo, lo_r), lo)
        hi = np.where(found, np.minimum(hi, hi_r), hi)
    hi = np.maximum(hi, lo)

    # 3. Grid search over [lo, hi], rows grouped by grid size.
    step = _BATCH_GRID_STEP_SIGMAS * sigma
    n_grid = (np.floor((hi - lo) / step).astype(np.intp) + 2)
    bucket = 8 * ((n_grid + 7) // 8)
    result = np.empty(rows)
    for size in np.unique(bucket):
        sel = np.flatnonzero(bucket == size)
        result[sel] = _grid_refine(v[sel], lo[sel], hi[sel], int(size), step, sigma)
    return result


def _grid_refine(v: np.ndarray, lo: np.ndarray, hi: np.ndarray, size: int, step: float,
                 sigma: float) -> np.ndarray:
    rows = v.shape[0]
    inv2s2 = np.float32(1.0 / (2.0 * sigma * sigma))
    v_rel = (v - lo[:, None]).astype(np.float32)
    span = (hi - lo).astype(np.float32)
    x_rel = np.minimum(np.arange(size, dtype=np.float32)[None, :] * np.float32(step), span[:, None])
    f = _density32(x_rel, v_rel, inv2s2)

    # The best few sampled local maxima, ranked by their parabola-interpolated height; each
    # brackets a local maximum of f within +-1 grid step: f(g) >= f(g - step), f(g + step).
    g, f_g = _best_peaks(x_rel, f, _N_REFINE)

    # Golden-section search in each bracket (keeps a point higher than both ends, so it
    # converges to a local maximum even where f is flat or convex), then two Newton steps.
    a = np.maximum(g - np.float32(step), np.float32(0.0))
    b = np.minimum(g + np.float32(step), span[:, None])
    phi = np.float32(_GOLDEN)
    c = b - phi * (b - a)
    d = a + phi * (b - a)
    fc = _density32(c, v_rel, inv2s2)
    fd = _density32(d, v_rel, inv2s2)
    for _ in range(_GOLDEN_ITERS):
        left = fc >= fd                       # a maximum lies in [a, d]: drop (d, b]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        keep_x = np.where(left, c, d)
        keep_f = np.where(left, fc, fd)
        new_x = np.where(left, b - phi * (b - a), a + phi * (b - a))
        new_f = _density32(new_x, v_rel, inv2s2)
        c = np.where(left, new_x, keep_x)
        fc = np.where(left, new_f, keep_f)
        d = np.where(left, keep_x, new_x)
        fd = np.where(left, keep_f, new_f)
    x = np.where(fc >= fd, c, d)

    inv_s2 = np.float32(1.0 / (sigma * sigma))
    for _ in range(_NEWTON_ITERS):
        dv = v_rel[:, None, :] - x[:, :, None]
        w = dv * dv
        w *= -inv2s2
        np.exp(w, out=w)
        s0 = w.sum(axis=2)
        w *= dv
        s1 = w.sum(axis=2)
        w *= dv
        s2 = w.sum(axis=2)
        curv = s0 - s2 * inv_s2                      # -f''·σ² (> 0 where f is concave)
        step_n = np.where(curv > 0, s1 / np.where(curv > 0, curv, np.float32(1.0)), np.float32(0.0))
        x = np.minimum(np.maximum(x + step_n, a), b)
    cands = np.concatenate([x, g], axis=1)
    f_c = np.concatenate([_density32(x, v_rel, inv2s2), f_g], axis=1)   # f at g: from the grid
    best = cands[np.arange(rows), np.argmax(f_c, axis=1)]
    return lo + best.astype(np.float64)


def _best_peaks(x: np.ndarray, f: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The k sampled local maxima of f (N, G) with the highest parabola-interpolated peak value.

    Returns their positions and sampled values, both (N, k).

    Edges count as local maxima when they are at least as high as their one neighbour. Rows with
    fewer than k local maxima repeat their best sample.
    """
    rows, size = f.shape
    ninf = np.float32(-np.inf)
    pad = np.full((rows, 1), ninf, dtype=np.float32)
    left = np.concatenate([pad, f[:, :-1]], axis=1)
    right = np.concatenate([f[:, 1:], pad], axis=1)
    is_peak = (f >= left) & (f >= right)
    lv = np.where(np.isfinite(left), left, f)
    rv = np.where(np.isfinite(right), right, f)
    denom = 2.0 * f - lv - rv
    safe = denom > 0
    peak_val = np.where(safe, f + (rv - lv) ** 2 / (8.0 * np.where(safe, denom, np.float32(1.0))), f)
    score = np.where(is_peak, peak_val, ninf)
    k = min(k, size)
    cand = np.argpartition(-score, k - 1, axis=1)[:, :k]
    r = np.arange(rows)[:, None]
    cand = np.where(np.isfinite(score[r, cand]), cand, np.argmax(f, axis=1)[:, None])
    return x[r, cand], f[r, cand]
