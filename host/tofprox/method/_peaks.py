# SPDX-License-Identifier: MIT
"""Peak positions: integer argmax (the paper) and optional sub-bin refinement."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline


__all__ = ["subbin_peaks", "gaussian_offsets", "SPLINE_HALF_WIDTH"]

#: Bins on each side of the peak that the cubic spline passes through.
SPLINE_HALF_WIDTH = 3


def subbin_peaks(X: np.ndarray, rows: np.ndarray, cols: np.ndarray, method: str) -> np.ndarray:
    """Fractional peak positions (in column units of X) near integer peaks ``X[rows, cols]``.

    Parameters
    ----------
    X : (N, w) histograms (any units).
    rows, cols : (K,) integer peak locations, each a maximum of its segment.
    method : "none" (return cols), "parabolic" (vertex of the parabola through the peak and
        its two neighbours, within +-0.5 bin), "gaussian" (vertex of the Gaussian through them,
        :func:`~tofprox.method._excess.subbin_position`) or "spline" (maximum of a not-a-knot
        cubic spline through the peak +-3 bins, searched within +-1 bin).
    """
    cols = np.asarray(cols, dtype=np.intp)
    rows = np.asarray(rows, dtype=np.intp)
    pos = cols.astype(np.float64)
    if method == "none" or len(cols) == 0:
        return pos
    w = X.shape[1]
    if method == "parabolic":
        ok = (cols > 0) & (cols < w - 1)
        r, c = rows[ok], cols[ok]
        ym, y0, yp = X[r, c - 1], X[r, c], X[r, c + 1]
        denom = ym - 2.0 * y0 + yp
        safe = denom < 0
        off = np.where(safe, 0.5 * (ym - yp) / np.where(safe, denom, -1.0), 0.0)
        pos[ok] = c + np.clip(off, -0.5, 0.5)
        return pos
    if method == "gaussian":
        ok = (cols > 0) & (cols < X.shape[1] - 1)
        r, c = rows[ok], cols[ok]
        pos[ok] += gaussian_offsets(X[r, c - 1], X[r, c], X[r, c + 1])
        return pos
    if method == "spline":
        for k, (r, c) in enumerate(zip(rows.tolist(), cols.tolist())):
            lo, hi = max(0, c - SPLINE_HALF_WIDTH), min(w - 1, c + SPLINE_HALF_WIDTH)
            if hi - lo < 3:
                continue
            xs = np.arange(lo, hi + 1)
            spline = CubicSpline(xs, X[r, lo:hi + 1])
            a, b = max(lo, c - 1), min(hi, c + 1)
            cands = [float(c)] + [float(t) for t in spline.derivative().roots(extrapolate=False)
                                  if a <= t <= b]
            pos[k] = max(cands, key=lambda t: float(spline(t)))
        return pos
    raise ValueError(f"unknown sub-bin method {method!r}; use none, parabolic, gaussian or spline")


def gaussian_offsets(ym: np.ndarray, y0: np.ndarray, yp: np.ndarray) -> np.ndarray:
    """:func:`~tofprox.method._excess.gaussian_offset` of (K,) arrays at once (the batch's form;
    tests/method/test_tofprox_distance.py checks they agree): the vertex offset in bins, within
    +-0.5, of the Gaussian through three samples (the parabola through the values where one is
    <= 0; 0 for a flat top)."""
    logs = (ym > 0) & (y0 > 0) & (yp > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(logs, np.log(np.where(logs, ym, 1.0)), ym)
        b = np.where(logs, np.log(np.where(logs, y0, 1.0)), y0)
        c = np.where(logs, np.log(np.where(logs, yp, 1.0)), yp)
    curv = a - 2.0 * b + c
    safe = curv < 0
    return np.where(safe, np.clip(0.5 * (a - c) / np.where(safe, curv, -1.0), -0.5, 0.5), 0.0)
