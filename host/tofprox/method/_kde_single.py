# SPDX-License-Identifier: MIT
"""The exact KDE mode of one histogram with few numpy calls (the single-frame fast path).

The mode is the global maximiser of ``f(x) = sum_i exp(-(x - h_i)² / 2σ²)`` (paper eq. 1). On one
80-bin window the cost is numpy call overhead, not arithmetic, so the search is built from a
handful of whole-array steps:

1. **Search interval.** The narrowest run of q = n/4 sorted values, of width W, gives a lower
   bound ``F0 = q·exp(-W²/8σ²)`` of the maximum (all q lie within W/2 of its centre). With
   r = 3σ and eps = exp(-r²/2σ²), ``f(x) <= #{i : |h_i - x| < r} + n·eps``, so a maximiser
   needs ``m = ceil(F0 - n·eps)`` values within r: it lies in ``[h_(m-1) - r, h_(n-m) + r]``
   (0-based sorted values: the m values near it include one at or above the m-th smallest and
   one at or below the m-th largest). Where that is wider than 16σ (an object's or the robot's
   bins in the window), the runs ``h_(j) .. h_(j+m-1)`` no wider than 2r narrow it to
   ``[min_j h_(j+m-1) - r, max_j h_(j) + r]``. Values more than 9σ outside the interval weigh
   below exp(-34) at every point searched below and are dropped.
2. **Coarse grid** at step s = σ/2 over that interval (an interval of more than MAX_GRID points,
   values spread over more than ~2,000σ, is searched piece by piece, see :func:`_search_pieces`).
3. **Candidates with a proof.** Every kernel has ``K'' >= -K/σ²``, so ``f'' >= -f*/σ²`` and the grid
   point nearest the maximiser x* (within s/2) has ``f >= f*·(1 - s²/8σ²) = f*·31/32``. Every grid
   point with f at least 31/32 of the sampled maximum is a candidate; x* lies within s/2 of one.
4. **Fine search.** Around every candidate g, the density at 13 points spaced h = σ/20 that cover
   ``[g - s/2, g + s/2]`` with one spare point on each side; the best of them lies within ~h/2 of
   its local maximum.
5. **Polish.** At the best fine sample x the power sums ``S_k = sum_i w_i (lo - h_i)^k``, k <= 5,
   w_i = exp(-(x - h_i)²/2σ²), give f' .. f^(5) exactly (Hermite polynomials of
   u = (x - h_i)/σ). The root of the quartic Taylor model of f' (a second-order series reversion
   from ``f'/f''``, then one Newton step) moves x to the maximum: the model's error is
   ``f^(6)·(h/2)^5/5!``, ~1e-8 count. The step is kept only where f is concave and it is at most h.

Every density is a matrix product: with b_i = lo - h_i and t = x - lo,
``-(x - h_i)²/2σ² = [-t²/2σ², -t/σ², -1/2σ²] · [1, b_i, b_i²]``, so the exponents of a whole grid
are one product of a cached (points, 3) table with the rows [1, b, b²] of ``B = [b^k]_{k<=5}``,
and the power sums are ``B · w``. Against the exact maximiser (a brute force then 8 Newton steps,
500 benchmark and synthetic windows) the result is off by at most ~2e-8 count; against a
0.001-count brute force (tests/method/test_preprocess.py, which requires a density loss below
1e-6) the density at the result has not been lower by more than ~1e-12.

On the benchmark windows (80 bins, ambient ~120 counts) the coarse grid has ~24 points and there are
~2.3 candidates: ~30 numpy calls and ~3,400 exponentials per histogram, ~18 µs per call on the
2-core development VM. The tables cost ~1 MB per bandwidth (at most 4 are kept).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["kde_mode_1d", "MAX_GRID"]

#: Coarse grid points of the cached tables; wider intervals are searched piece by piece.
MAX_GRID = 4096
_COARSE_STEP_SIGMAS = 0.5
_CANDIDATE_FRACTION = 1.0 - _COARSE_STEP_SIGMAS ** 2 / 8.0    # 31/32, see step 3
_FINE_PER_STEP = 10                                           # fine spacing h = s/10 = σ/20
_FINE_HALF = _FINE_PER_STEP // 2 + 1                          # 6: s/2 plus one spare point
_FINE_BLOCK = 2 * _FINE_HALF + 1                              # 13 fine points per candidate
_FINE_SPACING_SIGMAS = _COARSE_STEP_SIGMAS / _FINE_PER_STEP
_INTERVAL_SIGMAS = 3.0
_TAIL = math.exp(-0.5 * _INTERVAL_SIGMAS ** 2)                # eps of step 1
_NARROW_SIGMAS = 16.0     # below this width the order-statistic interval is used as it is
_FAR_SIGMAS = 9.0         # values this far outside the interval are dropped
_SLOW_EXP_SIGMAS = 27.0   # wider intervals: exponents clipped at -700 (exp's slow subnormal path)
_POWERS = 6               # rows of B: b^0 .. b^5
_TABLES: dict[float, tuple] = {}


def _tables(sigma: float) -> tuple:
    """Per-bandwidth constants: exponent rows of the coarse grid (MAX_GRID, 3) and of the fine
    points ``m·h`` for m = -6 .. 10·(MAX_GRID - 1) + 6 (row m + 6), and scalars in counts."""
    a = -0.5 / (sigma * sigma)
    step = _COARSE_STEP_SIGMAS * sigma
    h = _FINE_SPACING_SIGMAS * sigma

    def rows(t: np.ndarray) -> np.ndarray:
        return np.stack([a * t * t, 2.0 * a * t, np.full_like(t, a)], axis=1)

    coarse = rows(np.arange(MAX_GRID) * step)
    fine = rows(np.arange(-_FINE_HALF, _FINE_PER_STEP * (MAX_GRID - 1) + _FINE_HALF + 1) * h)
    if len(_TABLES) >= 4:
        _TABLES.clear()
    _TABLES[sigma] = tables = (coarse, fine, _INTERVAL_SIGMAS * sigma, 0.125 / (sigma * sigma),
                               1.0 / step, h, 1.0 / sigma)
    return tables


def kde_mode_1d(window, sigma: float = 5.0) -> float:
    """Global maximiser of the kernel density of one histogram window (the ambient DC, counts).

    Parameters
    ----------
    window : (n,) counts, n >= 1, finite.
    sigma : kernel bandwidth in counts (> 0).

    Returns
    -------
    float
        The DC offset in counts; ``f`` there is within 1e-6 (relative; ~1e-12 typical) of the
        global maximum.
    """
    v = np.array(window, dtype=np.float64)        # a copy, sorted in place (cheaper than np.sort)
    v.sort()
    n = v.size
    tables = _TABLES.get(sigma) or _tables(float(sigma))
    r, inv_8s2, inv_step = tables[2], tables[3], tables[4]

    # 1. Lower bound F0 from the narrowest run of q values, then the provable interval.
    q = max(1, n // 4)
    runs = v[q - 1:] - v[:n - q + 1]
    width = runs.item(runs.argmin())
    f0 = q * math.exp(-width * width * inv_8s2)
    need = math.ceil(f0 * (1.0 - 1e-9) - n * _TAIL - 1e-9)
    lo, hi = v.item(0), v.item(-1)
    if 1 < need <= n:
        lo = max(lo, v.item(need - 1) - r)
        hi = min(hi, v.item(n - need) + r)
        if hi - lo > _NARROW_SIGMAS * sigma:
            ok = ((v[need - 1:] - v[:n - need + 1]) <= 2.0 * r).nonzero()[0].tolist()
            if ok:                    # always, as F0 is attained; kept for round-off safety
                lo = max(lo, v.item(ok[0] + need - 1) - r)
                hi = min(hi, v.item(ok[-1]) + r)
    if int((hi - lo) * inv_step) + 2 <= MAX_GRID:
        return _search(v, lo, hi, sigma, tables)
    return _search_pieces(v, lo, hi, sigma, tables)


def _search_pieces(v: np.ndarray, lo: float, hi: float, sigma: float, tables: tuple) -> float:
    """Steps 2-5 on an interval of more than MAX_GRID coarse points (values spread over more than
    ~2,000σ), piece by piece of MAX_GRID - 2 steps on the same lattice. Only pieces within
    ``_FAR_SIGMAS`` σ of a value are searched: the maximiser is within σ·sqrt(2 ln n) of one
    (elsewhere f < n·exp(-ln n) = 1 <= f(h_i)). The piece result of highest density wins."""
    span = (MAX_GRID - 2) * _COARSE_STEP_SIGMAS * sigma
    far = _FAR_SIGMAS * sigma
    first = np.floor((v - far - lo) / span).astype(np.intp)
    last = np.floor((v + far - lo) / span).astype(np.intp)
    pieces = np.unique(np.concatenate([first, last]))      # far << span: at most these two
    pieces = pieces[(pieces >= 0) & (lo + pieces * span <= hi)].tolist()
    best_x, best_f = lo, -1.0
    for j in pieces:
        p_lo, p_hi = lo + j * span, min(hi, lo + (j + 1) * span)
        if v.searchsorted(p_lo - far) == v.searchsorted(p_hi + far, side="right"):
            continue                                        # no value near this piece
        x = _search(v, p_lo, p_hi, sigma, tables)
        near = v[v.searchsorted(x - far):v.searchsorted(x + far)] - x
        f = float(np.exp(near * near * (-0.5 / (sigma * sigma))).sum())
        if f > best_f:
            best_x, best_f = x, f
    return best_x


def _search(v: np.ndarray, lo: float, hi: float, sigma: float, tables: tuple) -> float:
    """Steps 2-5 over [lo, hi] (at most MAX_GRID coarse points) of the sorted values v."""
    coarse, fine, _, _, inv_step, h, inv_sigma = tables
    size = int((hi - lo) * inv_step) + 2
    far = _FAR_SIGMAS * sigma
    if v.item(-1) > hi + far:
        v = v[:v.searchsorted(hi + far)]
    if v.item(0) < lo - far:
        v = v[v.searchsorted(lo - far):]
    clip = hi - lo > _SLOW_EXP_SIGMAS * sigma

    # B = [1, b, b², .., b^5] with b = lo - h_i: B[:3] turns exponent tables into exponents.
    B = np.empty((_POWERS, v.size))
    B[0] = 1.0
    b1, b2, b3 = B[1], B[2], B[3]
    np.subtract(lo, v, out=b1)
    np.square(b1, out=b2)
    np.multiply(b2, b1, out=b3)
    np.multiply(b2, b2, out=B[4])
    np.multiply(b3, b2, out=B[5])
    B3 = B[:3]

    # 2.-3. Coarse grid at lo + k·s and the candidates that provably include x*'s neighbour.
    e = np.dot(coarse[:size], B3)
    if clip:
        np.maximum(e, -700.0, out=e)
    np.exp(e, out=e)
    f = e.dot(B[0])
    k = (f >= f[f.argmax()] * _CANDIDATE_FRACTION).nonzero()[0].tolist()

    # 4. Fine points (row i of the fine table is at lo + (i - 6)·h); adjacent candidates (the
    #    common case) share one contiguous run of rows.
    first = _FINE_PER_STEP * k[0]
    if k[-1] - k[0] == len(k) - 1:
        index = None
        rows = fine[first:_FINE_PER_STEP * k[-1] + _FINE_BLOCK]
    else:
        index = (_FINE_PER_STEP * np.array(k)[:, None] + np.arange(_FINE_BLOCK)).ravel()
        rows = fine[index]
    e = np.dot(rows, B3)
    if clip:
        np.maximum(e, -700.0, out=e)
    np.exp(e, out=e)
    j = int(e.dot(B[0]).argmax())
    t = ((first + j if index is None else int(index[j])) - _FINE_HALF) * h
    x_best = lo + t

    # 5. Polish: moments D_k = sum_i w_i (x - h_i)^k from the power sums (x - h_i = t + b_i), then
    #    g_k = sum_i w_i He_k(u_i) with u = (x - h)/σ, so that f^(k)(x) = (-1)^k g_k / σ^k.
    s0, s1, s2, s3, s4, s5 = B.dot(e[j]).tolist()
    ts0 = t * s0
    d1 = s1 + ts0
    d2 = s2 + t * (2.0 * s1 + ts0)
    c, c2 = inv_sigma, inv_sigma * inv_sigma
    g2 = d2 * c2 - s0
    if not g2 < 0.0:                  # not concave here (a flat top): the best sample stands
        return x_best
    d3 = s3 + t * (3.0 * s2 + t * (3.0 * s1 + ts0))
    d4 = s4 + t * (4.0 * s3 + t * (6.0 * s2 + t * (4.0 * s1 + ts0)))
    d5 = s5 + t * (5.0 * s4 + t * (10.0 * s3 + t * (10.0 * s2 + t * (5.0 * s1 + ts0))))
    g1 = d1 * c
    h3 = (d3 * c2 - 3.0 * d1) * c * 0.5                            # g3 / 2!
    h4 = ((d4 * c2 - 6.0 * d2) * c2 + 3.0 * s0) / 6.0              # g4 / 3!
    h5 = ((d5 * c2 - 10.0 * d3) * c2 + 15.0 * d1) * c / 24.0       # g5 / 4!
    # f'(x + στ)·σ = -g1 + g2·τ - h3·τ² + h4·τ³ - h5·τ⁴ (+ O(τ⁵)): its root near 0.
    tau = g1 / g2
    tau *= 1.0 + tau * h3 / g2
    tau -= ((tau * (g2 - tau * (h3 - tau * (h4 - tau * h5))) - g1)
            / (g2 - tau * (2.0 * h3 - tau * (3.0 * h4 - 4.0 * tau * h5))))
    step = tau * sigma
    if abs(step) <= h:
        x_best += step
    return x_best
