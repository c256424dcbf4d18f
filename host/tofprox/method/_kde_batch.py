# SPDX-License-Identifier: MIT
"""Batched exact KDE mode of sorted rows (the ambient DC estimate), ~3 µs per 80-value row.

For each sorted row h (n values, counts) find the global maximiser x* of
``f(x) = sum_i exp(-(x - h_i)² / 2σ²)`` (to f(x) >= (1 - 1e-6)·f(x*); typically ~1e-8):

1. **Lower bound** F0 = f at the centre of the densest run of n//4 sorted values (of the runs
   starting at even indices; float32, less a bound on its rounding).
2. **Provable interval.** With eps(r) = exp(-r²/2σ²), f(x) <= #{i : |h_i - x| < r} + n·eps(r), so
   f(x) >= F0 needs m(r) = ceil(F0 - n·eps(r)) values within r of x: fewer than m values lie
   below h_(m-1) and above h_(n-m), so x* is in ``[h_(m-1) - r, h_(n-m) + r]`` for every r
   (r = 2σ, 2.5σ, 3σ), intersected with [min h, max h]. Rows are grouped by node count.
3. **Exact grid with derivatives.** Nodes lo + g·s (s = σ) in blocks of <= 11; per block
   centre c, exp(-(c + j·s - h)²/2σ²) = c_j·T0·q^j with d = h - c, T0 = exp(-d²/2σ²),
   q = exp(d·s/σ²), c_j = exp(-j²s²/2σ²): one multiply and one matrix-vector product per node
   give f and f' at every node (float32; |d| clipped to 9σ, >= 4σ from every node of the block,
   which keeps all exponents in float32's normal range and changes f by < n·exp(-8)).
4. **Candidates.** On a cell the cubic Hermite interpolant H of (f, f') is within
   ``err = s⁴/384·max|f⁗| <= 3n·s⁴/(384σ⁴)`` (plus clipping and rounding terms) of f, so the
   cell holding x* has max H >= max_g f(g) - err. Candidates: cells whose cubic has an interior
   local maximum that high (rows without any: their best node). H is below
   max(f0, f1) + max|p - Δ|/4 on a cell (chord bound), which prefilters the cells. Candidates form
   one flat list, ~1.0-1.1 per row.
5. **Refinement.** From the cubic's maximiser (~0.03 count off), one float32 Halley step on f'
   (moments s_k = Σw·dv^k, w = exp(-dv²/2σ²), dv = h - x: σ²·f' = s1,
   curv = s0 - s2/σ² = -σ²·f'', the third derivative from s3), kept inside the cell ± s/2, else
   bisection. Convergence test at the new point: Newton step |s1/curv| < 2e-3 count with
   curv >= 1e-3·f, which bounds the loss in f by ~8e-8 relative (float32 rounding moves that
   step by < 1e-4 count). Candidates that fail get up to six float64 safeguarded Newton steps.
   A row's mode is its candidate with the highest float64 f (evaluated only in rows with several
   candidates). Rows with a candidate that still fails, or with more than 200 nodes (sparse
   rows), are recomputed one by one by :func:`tofprox.method._kde_single.kde_mode_1d`, which
   makes no such assumptions.

Not proven: that the cell holding x* always shows an interior cubic maximum (a near-degenerate
flat top could hide it within err); tests/method/test_kde_batch.py checks against brute force.
"""

from __future__ import annotations

import math

import numpy as np

from tofprox.method import _kde_single
from tofprox.method._validate import InvalidInputError

__all__ = ["kde_mode_sorted"]

_STEP_SIGMAS = 1.0           # node spacing s / σ
_BLOCK_NODES = 11            # nodes per recurrence block (half-width <= 5σ)
_CLIP_SIGMAS = 9.0           # |h - block centre| clipped here (float32 exponents stay > -86)
_CLIP_GAP = 4.0              # clipped values are >= 4σ from every node of their block
_NEWTON64 = 6                # float64 Newton steps on the candidates not converged in float32
_RADII_SIGMAS = (2.0, 2.5, 3.0)
_TRUST_STEP = 2e-3           # counts
_CHUNK = 2048                # rows per block of work (fewer numpy calls per row)
_GRID_CHUNK = 512            # rows per grid evaluation (its temporaries stay in L2)
_MAX_NODES = 200             # wider rows (sparse data) go to the general path
_NODE_BUCKETS = (4, 6, 8, 9, 10, 11, 12, 14, 16, 20, 24, 30, 40, 50, 64, 80, 100, 150, _MAX_NODES)


def kde_mode_sorted(v, sigma: float) -> np.ndarray:
    """Global maximiser of the Gaussian kernel density of each sorted row (the DC offset, counts).

    Parameters
    ----------
    v : (N, n) float64 counts, finite, every row sorted ascending, n >= 1.
    sigma : kernel bandwidth in counts (> 0).

    Returns
    -------
    (N,) float64 modes in counts; the density there is within 1e-6 (relative) of its maximum.
    """
    v = np.ascontiguousarray(v, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] == 0:
        raise InvalidInputError(f"kde_mode_sorted needs (N, n) values with n >= 1, got {v.shape}",
                                "pass a 2-D array of histogram windows, each row sorted ascending")
    sigma = float(sigma)
    if not sigma > 0:
        raise InvalidInputError(f"kde_mode_sorted needs a positive kernel width, got sigma={sigma}",
                                "use the paper's sigma = 5 counts")
    rows, n = v.shape
    s = _STEP_SIGMAS * sigma
    lo = np.empty(rows)
    hi = np.empty(rows)
    for start in range(0, rows, _CHUNK):
        lo[start:start + _CHUNK], hi[start:start + _CHUNK] = _interval(v[start:start + _CHUNK], sigma)
    nodes = np.floor((hi - lo) / s).astype(np.intp) + 2
    bucket = np.searchsorted(np.asarray(_NODE_BUCKETS), nodes)
    out = np.empty(rows)
    redo = np.zeros(rows, dtype=bool)
    for b in np.unique(bucket):
        sel = np.flatnonzero(bucket == b)
        if b == len(_NODE_BUCKETS):
            redo[sel] = True
            continue
        for k in range(0, sel.size, _CHUNK):
            part = sel[k:k + _CHUNK]
            out[part], redo[part] = _solve(v[part], lo[part], _NODE_BUCKETS[b], sigma)
    for i in np.flatnonzero(redo).tolist():              # rare: the general one-row search
        out[i] = _kde_single.kde_mode_1d(v[i], sigma)
    return out


def _interval(v: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Steps 1-2: a search interval [lo, hi] (counts) that holds every row's global maximiser.

    The lower bound F0 is computed from float32 copies of the values and seed; rounding moves each
    difference by at most 2^-22·(|seed| + |h - seed|), which moves f by at most n·max|K'| times
    that (subtracted; max|K'| = e^-1/2 / σ).
    """
    rows, n = v.shape
    r_idx = np.arange(rows)
    v32 = v.astype(np.float32)
    m4 = max(1, n // 4)
    j = 2 * np.argmin(v32[:, m4 - 1::2] - v32[:, :n - m4 + 1:2], axis=1)   # every other run
    first = r_idx * n                                     # flat index of each row's h_(0)
    flat32 = v32.ravel()
    seed = np.float32(0.5) * (flat32[first + j] + flat32[first + (j + m4 - 1)])
    u = v32 - seed[:, None]
    u *= u
    u *= np.float32(-0.5 / (sigma * sigma))
    np.maximum(u, np.float32(-80.0), out=u)               # no float32 subnormals (slow)
    np.exp(u, out=u)
    f0 = (u @ np.ones(n, dtype=np.float32)).astype(np.float64) * (1.0 - 1e-5)
    # Rounding of the values that matter (within 8σ of the seed; farther ones add < e^-32 each).
    f0 -= n * (math.exp(-0.5) / sigma) * 2.0 ** -22 * (np.abs(seed) + 8.0 * sigma) + n * math.exp(-32.0)
    flat = v.ravel()
    lo = v[:, 0].copy()
    hi = v[:, -1].copy()
    for r_sig in _RADII_SIGMAS:
        m = np.ceil(f0 - (n * math.exp(-0.5 * r_sig * r_sig) + 1e-6))
        np.clip(m, 1, n, out=m)
        m = m.astype(np.intp)
        np.maximum(lo, flat[first + (m - 1)] - r_sig * sigma, out=lo)
        np.minimum(hi, flat[first + (n - m)] + r_sig * sigma, out=hi)
    return lo, np.maximum(hi, lo)


def _grid(rel: np.ndarray, size: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Step 3: f and σ²·f' at the nodes g·s (g = 0..size-1) from rel = h - lo (float32, clipped).

    Returns two (rows, size) float64 arrays.
    """
    rows, n = rel.shape
    s = _STEP_SIGMAS * sigma
    inv_s2 = 1.0 / (sigma * sigma)
    reach = np.float32(_CLIP_SIGMAS * sigma)
    f = np.empty((rows, size))
    df = np.empty((rows, size))
    ones = np.ones(n, dtype=np.float32)
    quad = np.empty((2, 2, rows, n), dtype=np.float32)  # [up, down] x [T, T·d]
    mult = np.empty((2, 1, rows, n), dtype=np.float32)  # [q, 1/q]
    flat = quad.reshape(4 * rows, n)
    n_blocks = -(-size // _BLOCK_NODES)
    per_block = -(-size // n_blocks)
    for g0 in range(0, size, per_block):
        g1 = min(size, g0 + per_block)
        gc = (g0 + g1 - 1) // 2
        d = rel - np.float32(gc * s)
        np.clip(d, -reach, reach, out=d)
        t0 = quad[0, 0]
        np.multiply(d, d, out=t0)
        t0 *= np.float32(-0.5 * inv_s2)
        np.exp(t0, out=t0)
        np.multiply(t0, d, out=quad[0, 1])
        d *= np.float32(s * inv_s2)
        np.exp(d, out=mult[0, 0])
        np.reciprocal(mult[0, 0], out=mult[1, 0])
        half = max(gc - g0, g1 - 1 - gc)
        sums = np.empty((half + 1, 2, 2, rows), dtype=np.float32)   # [j, up/down, T/T·d]
        np.matmul(quad[0].reshape(2 * rows, n), ones, out=sums[0, 0].reshape(2 * rows))
        for j in range(1, half + 1):
            if j == 1:
                np.multiply(quad[0], mult[1], out=quad[1])
                quad[0] *= mult[0]
            else:
                quad *= mult
            np.matmul(flat, ones, out=sums[j].reshape(4 * rows))
        off = np.arange(g0 - gc, g1 - gc)
        node_sums = sums[np.abs(off), (off < 0).astype(np.intp)]     # (nodes, 2, rows)
        c_j = np.exp(-0.5 * (off * s) ** 2 * inv_s2)
        s0 = node_sums[:, 0].T.astype(np.float64)
        f[:, g0:g1] = s0 * c_j
        df[:, g0:g1] = (node_sums[:, 1].T - s0 * (off * s)) * c_j
    return f, df


def _cubic_max(f0, f1, p0, p1) -> tuple[np.ndarray, np.ndarray]:
    """Step 4: interior local maximiser t in (0, 1) of the Hermite cubic of each cell, and its value.

    f0, f1: f at the cell ends; p0, p1: f' there times the cell width. Cells without an interior
    local maximum get value -inf.
    """
    a = 6.0 * (f0 - f1) + 3.0 * (p0 + p1)
    b = 6.0 * (f1 - f0) - 4.0 * p0 - 2.0 * p1
    disc = b * b - 4.0 * a * p0
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(b < 0, 2.0 * p0 / (root - b), (-b - root) / (2.0 * a))
    ok = (disc >= 0) & (t > 0) & (t < 1)
    t = np.where(ok, t, 0.5)
    t2 = t * t
    t3 = t2 * t
    val = (f0 * (2 * t3 - 3 * t2 + 1) + p0 * (t3 - 2 * t2 + t) + f1 * (3 * t2 - 2 * t3)
           + p1 * (t3 - t2))
    return t, np.where(ok, val, -np.inf)


def _solve(v: np.ndarray, lo: np.ndarray, size: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Steps 3-5 for rows sharing one node count. Returns (modes, rows to recompute)."""
    rows, n = v.shape
    s = _STEP_SIGMAS * sigma
    inv_s2 = 1.0 / (sigma * sigma)
    reach = _CLIP_SIGMAS * sigma
    rel = (v - lo[:, None]).astype(np.float32)
    np.clip(rel, np.float32(-reach), np.float32((size - 1) * s + reach), out=rel)
    f = np.empty((rows, size))
    df = np.empty((rows, size))
    for start in range(0, rows, _GRID_CHUNK):
        stop = start + _GRID_CHUNK
        f[start:stop], df[start:stop] = _grid(rel[start:stop], size, sigma)

    # Step 4. On a cell, the cubic differs from the chord by t(1-t)·((1-t)(p0-Δ) - t(p1-Δ))
    # (Δ = f1 - f0), so it stays below max(f0, f1) + max|p - Δ|/4: only cells where that reaches
    # f_max - err can hold a candidate.
    f_max = f.max(axis=1)
    err = (3.0 * n * _STEP_SIGMAS ** 4 / 384.0 + 2.0 * n * math.exp(-0.5 * _CLIP_GAP ** 2)
           + 1e-5 * f_max)
    p = df * (s * inv_s2)                                 # f' times the cell width
    delta = f[:, 1:] - f[:, :-1]
    bound = np.maximum(np.abs(p[:, :-1] - delta), np.abs(p[:, 1:] - delta))
    bound *= 0.25
    bound += np.maximum(f[:, :-1], f[:, 1:])
    cells = size - 1
    k = np.flatnonzero(bound >= (f_max - err)[:, None])
    c_row = k // cells
    c_cell = k - c_row * cells
    k += c_row                                            # flat index of the cell's left node
    f_flat, p_flat = f.ravel(), p.ravel()
    t, val = _cubic_max(f_flat[k], f_flat[k + 1], p_flat[k], p_flat[k + 1])
    keep = val >= f_max[c_row] - err[c_row]
    c_row, c_cell, t = c_row[keep], c_cell[keep], t[keep]
    x = (c_cell + t) * s                                  # relative to lo
    left = (c_cell - 0.5) * s
    none = np.ones(rows, dtype=bool)
    none[c_row] = False
    if none.any():                       # e.g. all values equal: start at the best node
        extra = np.flatnonzero(none)
        g = np.argmax(f[extra], axis=1)
        c_row = np.concatenate([c_row, extra])
        x = np.concatenate([x, g * s])
        left = np.concatenate([left, (g - 1) * s])
    right = left + 2.0 * s

    # Step 5: a float32 Newton step from the cubic's maximiser, the convergence test at the
    # result (float32: its rounding moves the step by < 1e-4 count here), then float64 steps on
    # the few candidates not yet converged.
    u = rel[c_row]
    s0, s1, curv, s3 = _moments(u, x.astype(np.float32), inv_s2, third=True)
    # Halley's step on f' (cubic convergence; the cubic's maximiser is ~0.03 count off): a Newton
    # step with the curvature corrected by the third derivative, curv - s1·(s3/σ² - 3·s1)/(2σ²·curv).
    corr = curv - s1 * (s3 * inv_s2 - 3.0 * s1) * (0.5 * inv_s2) / np.where(curv > 0, curv, 1.0)
    halley = (curv > 0) & (corr > 0.5 * curv)
    x, left, right = _newton_step(x, left, right, s1, np.where(halley, corr, curv))
    s0, s1, curv = _moments(u, x.astype(np.float32), inv_s2)
    trusted = _converged(s0, s1, curv)
    bad = np.flatnonzero(~trusted)
    if bad.size:
        vr = v[c_row[bad]] - lo[c_row[bad]][:, None]
        xb, lb, rb = x[bad], left[bad], right[bad]
        s0b, s1b, cb = _moments(vr, xb, inv_s2)
        done = _converged(s0b, s1b, cb)
        for _ in range(_NEWTON64):
            if done.all():
                break
            xn, lb, rb = _newton_step(xb, lb, rb, s1b, cb)
            xb = np.where(done, xb, xn)
            s0b, s1b, cb = _moments(vr, xb, inv_s2)
            done = _converged(s0b, s1b, cb)
        x[bad], s0[bad], trusted[bad] = xb, s0b, done

    # The best candidate of each row by float64 f (only rows with several candidates need it).
    if none.any():
        order = np.argsort(c_row, kind="stable")
        c_row, x, s0, trusted = c_row[order], x[order], s0[order], trusted[order]
    new_row = np.concatenate([[True], c_row[1:] != c_row[:-1]])
    modes = np.empty(rows)
    if new_row.all():
        modes[c_row] = lo[c_row] + x
    else:
        in_shared = ~new_row                              # every candidate of a multi-candidate row
        in_shared[:-1] |= ~new_row[1:]
        shared = np.flatnonzero(in_shared)
        vr = v[c_row[shared]] - lo[c_row[shared]][:, None]
        s0[shared] = _moments(vr, x[shared], inv_s2)[0]
        starts = np.flatnonzero(new_row)
        group = np.cumsum(new_row) - 1
        is_best = s0 == np.maximum.reduceat(s0, starts)[group]
        modes[c_row[is_best]] = lo[c_row[is_best]] + x[is_best]    # ties: any of the equal ones
    redo = np.zeros(rows, dtype=bool)
    redo[c_row[~trusted]] = True
    return modes, redo


def _moments(vr: np.ndarray, x: np.ndarray, inv_s2: float, third: bool = False):
    """Σw, Σw·dv and curv = Σw - Σw·dv²/σ² (and Σw·dv³ if third) as float64; dv = h - x.

    w = exp(-dv²/2σ²), so f = Σw, σ²·f' = Σw·dv, σ⁴·f'' = -curv·σ². Computed in vr's dtype.
    """
    dtype = vr.dtype.type
    k, n = vr.shape
    powers = np.empty((4 if third else 3, k, n), dtype=dtype)
    dv = vr - x[:, None]
    w = powers[0]
    np.multiply(dv, dv, out=w)
    w *= dtype(-0.5 * inv_s2)
    np.maximum(w, dtype(-80.0), out=w)        # no float32 subnormals (slow) from far values
    np.exp(w, out=w)
    for p in range(1, powers.shape[0]):
        np.multiply(powers[p - 1], dv, out=powers[p])
    sums = (powers.reshape(-1, n) @ np.ones(n, dtype=dtype)).reshape(-1, k).astype(np.float64)
    curv = sums[0] - sums[2] * inv_s2
    return (sums[0], sums[1], curv, sums[3]) if third else (sums[0], sums[1], curv)


def _converged(s0, s1, curv) -> np.ndarray:
    """Newton step |s1 / curv| below _TRUST_STEP where f is not nearly flat (curv >= 1e-3·f)."""
    return (curv >= 1e-3 * s0) & (np.abs(s1) < _TRUST_STEP * curv)


def _newton_step(x, left, right, s1, curv):
    """Newton step on f' (step = s1 / curv) inside the bracket, else bisection; bracket updated."""
    up = s1 > 0                                   # f' > 0: a maximum lies to the right
    left = np.where(up, np.maximum(left, x), left)
    right = np.where(up, right, np.minimum(right, x))
    nxt = x + s1 / np.where(curv > 0, curv, 1.0)
    inside = (curv > 0) & (nxt >= left) & (nxt <= right)
    return np.where(inside, nxt, 0.5 * (left + right)), left, right
