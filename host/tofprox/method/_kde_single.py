# SPDX-License-Identifier: MIT
"""The exact KDE mode of one histogram with few numpy calls (the single-frame fast path).

The mode is the global maximiser of ``f(x) = sum_i exp(-(x - h_i)² / 2σ²)`` (paper eq. 1). On one
80-bin window the cost is numpy call overhead, not arithmetic, so the search is built from a
handful of whole-array steps:

1. **Search interval.** The narrowest run of q = n/4 sorted values, of width W, gives a lower
   bound ``F0 = q·exp(-W²/8σ²)`` of the maximum (all q lie within W/2 of its centre). With
   r = 3σ and eps = exp(-r²/2σ²), ``f(x) <= #{i : |h_i - x| < r} + n·eps``, so a maximiser
   needs ``m = ceil(F0 - n·eps)`` values within r: it lies in
   ``[min_j h_(j+m-1) - r, max_j h_(j) + r]`` over the sorted runs with ``h_(j+m-1) - h_(j) <= 2r``.
2. **Coarse grid** at step s = σ/2 over that interval.
3. **Candidates with a proof.** Every kernel has ``K'' >= -K/σ²``, so ``f'' >= -f*/σ²`` and the grid
   point nearest the maximiser x* (within s/2) has ``f >= f*·(1 - s²/8σ²) = f*·31/32``. Every grid
   point with f at least 31/32 of the sampled maximum is a candidate; x* lies within s/2 of one.
4. **Fine search.** Around every candidate g, the density at 13 offsets spaced σ/20 that cover
   ``[g - s/2, g + s/2]`` with one spare point on each side, then a parabola through the best
   sample and its neighbours (~0.003 count), then one Newton step on f' (kept only where f is
   concave and the step is below a tenth of the spacing) brings the position to ~1e-5 count.
   Against a 0.001-count brute force (tests/method/test_preprocess.py, which requires a loss
   below 1e-6) the density at the result has not been lower by more than ~1e-12.

On the benchmark windows (80 bins, ambient ~120 counts) the coarse grid has ~20 points and there are
~2.3 candidates: ~30 numpy calls and ~4,000 exponentials per histogram.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

__all__ = ["kde_mode_1d", "MAX_GRID"]

#: Coarse grid points beyond which :func:`kde_mode_1d` hands over to the batch path (wide spread).
MAX_GRID = 4096
_COARSE_STEP_SIGMAS = 0.5
_CANDIDATE_FRACTION = 1.0 - _COARSE_STEP_SIGMAS ** 2 / 8.0    # 31/32, see step 3
_FINE_SPACING_SIGMAS = _COARSE_STEP_SIGMAS / 10.0
_FINE_OFFSETS_SIGMAS = _FINE_SPACING_SIGMAS * np.arange(-6, 7, dtype=np.float64)
_INTERVAL_SIGMAS = 3.0
_FAR_SIGMAS = 12.0
_NEIGHBOURS = np.array([-1.0, 0.0, 1.0])
_ARANGE = np.arange(MAX_GRID, dtype=np.float64)
_ONES = np.ones(256)


def _ones(n: int) -> np.ndarray:
    """A length-n vector of ones (density = np.dot(exp-matrix, ones): BLAS beats a reduction)."""
    return _ONES[:n] if n <= _ONES.size else np.ones(n)


@lru_cache(maxsize=8)
def _offsets(sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Coarse grid offsets ``k·s`` (MAX_GRID,) and fine offsets (F,) for one bandwidth, in counts."""
    return _ARANGE * (_COARSE_STEP_SIGMAS * sigma), _FINE_OFFSETS_SIGMAS * sigma


def kde_mode_1d(window, sigma: float = 5.0) -> float:
    """Global maximiser of the kernel density of one histogram window (the ambient DC, counts).

    Parameters
    ----------
    window : (n,) counts, n >= 1, finite.
    sigma : kernel bandwidth in counts (> 0).

    Returns
    -------
    float
        The DC offset in counts; ``f`` there is within 1e-6 (relative; ~1e-7 typical) of the
        global maximum.
    """
    v = np.array(window, dtype=np.float64)        # a copy, sorted in place (cheaper than np.sort)
    v.sort()
    n = v.size
    inv_2s2 = -0.5 / (sigma * sigma)
    r = _INTERVAL_SIGMAS * sigma

    # 1. Lower bound F0 from the narrowest run of q values (step 1), then the provable interval.
    q = max(1, n // 4)
    width = float(np.minimum.reduce(v[q - 1:] - v[:n - q + 1]))
    f0 = q * math.exp(width * width * 0.25 * inv_2s2)
    need = math.ceil(f0 * (1.0 - 1e-9) - n * math.exp(-0.5 * _INTERVAL_SIGMAS ** 2) - 1e-9)
    lo, hi = float(v[0]), float(v[-1])
    if 1 < need <= n:
        ok = (v[need - 1:] - v[:n - need + 1]) <= 2.0 * r
        first = int(ok.argmax())
        if ok[first]:                 # always, as F0 is attained; kept for round-off safety
            last = ok.size - 1 - int(ok[::-1].argmax())
            lo = max(lo, float(v[first + need - 1]) - r)
            hi = min(hi, float(v[last]) + r)
    step = _COARSE_STEP_SIGMAS * sigma
    size = int((hi - lo) / step) + 2
    if size > MAX_GRID:
        from tofprox.method._preprocess import kde_mode   # a very wide spread: the batch path
        return float(kde_mode(v, sigma))

    # Values beyond 12σ of the interval weigh < exp(-72) anywhere in it; moving them to 12σ keeps
    # every exponent above exp's slow underflow range (~5x slower below -708).
    v = np.minimum(np.maximum(v, lo - _FAR_SIGMAS * sigma), hi + _FAR_SIGMAS * sigma)

    # 2.-3. Coarse grid and the candidates that provably include the maximiser's neighbour.
    coarse_offsets, fine_offsets = _offsets(float(sigma))
    x = coarse_offsets[:size] + lo
    x[-1] = hi                        # the last step may be short
    d = x[:, None] - v
    d *= d
    f = np.dot(np.exp(np.multiply(d, inv_2s2, out=d), out=d), _ones(n))
    g = x[f >= np.maximum.reduce(f) * _CANDIDATE_FRACTION]

    # 4. Fine samples around every candidate, then a parabola through the best one.
    xs = g[:, None] + fine_offsets                                 # (C, F)
    d = xs.reshape(-1, 1) - v
    d *= d
    fs = np.dot(np.exp(np.multiply(d, inv_2s2, out=d), out=d), _ones(n)).reshape(xs.shape)
    col, row = divmod(int(fs.argmax()), fs.shape[1])
    x_best = float(xs[col, row])
    spacing = _FINE_SPACING_SIGMAS * sigma
    if 0 < row < fs.shape[1] - 1:
        fm, fc, fp = float(fs[col, row - 1]), float(fs[col, row]), float(fs[col, row + 1])
    else:      # the best sample ends its candidate's block (blocks overlap): sample its neighbours
        d = np.subtract.outer(x_best + spacing * _NEIGHBOURS, v)
        fm, fc, fp = np.exp(d * d * inv_2s2).sum(axis=1).tolist()
    denom = fm - 2.0 * fc + fp
    if denom >= 0.0:                  # not concave here (a flat top): the best sample stands
        return x_best
    x_best += spacing * 0.5 * (fm - fp) / denom
    # One Newton step on f' from the vertex (quadratic convergence: ~1e-3 -> ~1e-7 count), kept
    # only where f is concave and the step stays within a tenth of the sample spacing.
    dv = v - x_best
    w = np.exp(dv * dv * inv_2s2)
    wd = w * dv
    curv = float(np.dot(w, _ones(n))) - float(np.dot(wd, dv)) / (sigma * sigma)    # -f''·σ²
    if curv > 0.0:
        newton = float(np.dot(wd, _ones(n))) / curv
        if abs(newton) <= 0.1 * spacing:
            x_best += newton
    return x_best
