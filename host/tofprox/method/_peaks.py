# SPDX-License-Identifier: MIT
"""Peak positions: integer argmax (the paper) and optional sub-bin refinement."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from tofprox.method._excess import subbin_position

__all__ = ["subbin_peaks", "SPLINE_HALF_WIDTH"]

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
        return np.array([subbin_position(X[r], c) for r, c in zip(rows.tolist(), cols.tolist())],
                        dtype=np.float64)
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
