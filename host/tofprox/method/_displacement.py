# SPDX-License-Identifier: MIT
"""Displacement interpolation of histograms: blend quantile functions, not bin values.

Linear (barycentric) blending of two histograms whose peak sits at bins 30 and 31 predicts two
half-height peaks; the robot gives one peak at 30.5. In one dimension the optimal-transport
(Wasserstein-2) barycentre of densities is exact and cheap: its quantile function is the
weighted mean of the quantile functions. So each node's non-negative profile ``A_v`` (b bins)
is stored as its mass and its quantile function at ``L + 1`` equally spaced levels, these are
blended with the interpolator's barycentric weights, and the blended quantile function is turned
back into bin masses (the CDF at the bin edges, by one ``np.interp`` over all rows at once).

Within a bin the CDF is the monotone cubic through its values at the bin edges (a sampled
pulse, not a uniform block). The reconstruction takes the CDF as linear between the quantile
levels, which leaves a small residual at the nodes; it is stored per node
(``A_v - reconstruct(A_v)``) and blended linearly, so the prediction is exact at every node.

Units: columns are bins of the detection range; positions are in bins from its first bin edge.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.interpolate import PchipInterpolator

try:        # np.interp's compiled core, without its Python-level checks (~1 µs a call; same result)
    from numpy._core.multiarray import interp as _interp
except ImportError:                                          # numpy < 2
    _interp = np.interp

__all__ = ["DEFAULT_LEVELS", "quantile_functions", "DisplacementTable"]

#: Quantile levels per profile (L): two per detection bin of the paper's 66-bin range, so a
#: level never spans more than about half a bin of a peak (the reconstruction residual is kept
#: per node anyway, so L trades only speed against how smooth the residual is).
DEFAULT_LEVELS = 128

#: Points per bin at which the smooth CDF is evaluated to invert it.
_FINE = 16


def quantile_functions(A: np.ndarray, levels: int = DEFAULT_LEVELS) -> tuple[np.ndarray, np.ndarray]:
    """``(mass (P,), Qf (P, levels + 1))`` of non-negative profiles A (P, b).

    ``Qf[v, k]`` is the position (bins from the first edge, in [0, b]) below which a fraction
    ``k / levels`` of profile v's mass lies. The CDF between bin edges is the monotone cubic
    (PCHIP) through its values at the edges, i.e. the mass is spread smoothly across a bin as a
    sampled pulse is, not uniformly (uniform spreading blurs a peak moved by a fraction of a
    bin). A profile without mass gets a constant quantile function at the range's centre.
    """
    A = np.asarray(A, dtype=np.float64)
    P, b = A.shape
    if (A < 0).any():
        raise ValueError("quantile_functions needs non-negative profiles")
    mass = A.sum(axis=1)
    Qf = np.full((P, levels + 1), b / 2.0)
    lv = np.arange(levels + 1) / levels
    has = np.flatnonzero(mass > 0)
    if not len(has):
        return mass, Qf
    edges = np.arange(b + 1, dtype=np.float64)
    C = np.concatenate([np.zeros((len(has), 1)), np.cumsum(A[has], axis=1)], axis=1) / mass[has, None]
    C[:, -1] = 1.0
    fine = np.linspace(0.0, b, b * _FINE + 1)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):   # flat CDF pieces: slope 0
        Cf = np.clip(PchipInterpolator(edges, C, axis=1)(fine), 0.0, 1.0)
    np.maximum.accumulate(Cf, axis=1, out=Cf)             # monotone to the last rounding bit
    for i, v in enumerate(has):
        c = Cf[i]
        lo = int(np.searchsorted(c, 0.0, side="right")) - 1   # last point before any mass
        hi = int(np.searchsorted(c, 1.0, side="left"))        # first point with all of it
        Qf[v] = np.interp(lv, c[lo:hi + 1], fine[lo:hi + 1])
    return mass, Qf


@lru_cache(maxsize=16)
def _stacking(rows: int, L1: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(row shifts (rows, 1), fp (rows * L1,), x (rows * (b + 1),))`` of the one-interp CDF of
    :meth:`DisplacementTable.finish` (read-only): row r's positions move by ``r (b + 1)`` and its
    CDF values by r, so the rows concatenated are one monotone function."""
    shift = np.arange(rows, dtype=np.float64)[:, None]
    fp = (np.arange(L1) / (L1 - 1) + shift).ravel()
    x = np.arange(rows * (b + 1), dtype=np.float64)
    for a in (shift, fp, x):
        a.setflags(write=False)
    return shift * (b + 1), fp, x


class DisplacementTable:
    """Per-node columns that :func:`~tofprox.method._interpolate.blend` mixes for displacement
    interpolation of k non-negative per-node statistics (b bins each), and the step back.

    ``A`` is (P, b) (one statistic) or (P, k, b) (k side by side, e.g. mean and variance). The
    table is ``[residuals (k b) | masses (k) | quantile functions (k (L + 1))]`` per node, the
    j-th quantile function stored plus ``j (b + 1)``. A blend of rows gives the linear blend of
    all of them (weights sum to 1), from which :meth:`finish` returns the predicted profiles:
    the CDF at the bin edges of every row and statistic by one ``np.interp`` (row r's k
    functions moved by a further ``r k (b + 1)``, so all of them concatenated are monotone and
    the gaps between them interpolate to the function's own 0 or 1), then bin masses as its
    differences (the shifts cancel, to ~1e-16 x rows) times the blended mass, plus the residual.
    The residual ``A - reconstruct(A)`` (the CDF is taken as linear between quantile levels)
    makes the prediction exact at every node.
    """

    def __init__(self, A: np.ndarray, levels: int = DEFAULT_LEVELS) -> None:
        A = np.asarray(A, dtype=np.float64)
        self._one = A.ndim == 2
        A3 = A[:, None, :] if self._one else A
        P, self.k, self.b = A3.shape
        self._L1 = levels + 1
        self._stack_one = _stacking(self.k, self._L1, self.b)
        mass, Qf = quantile_functions(np.maximum(A3.reshape(P * self.k, self.b), 0.0), levels)
        Qf = Qf.reshape(P, self.k, self._L1) + (self.b + 1) * np.arange(self.k)[:, None]
        self.columns = np.concatenate([np.zeros((P, self.k * self.b)), mass.reshape(P, self.k),
                                       Qf.reshape(P, -1)], axis=1)
        recon = self.finish(self.columns)
        self.columns[:, :self.k * self.b] = (A3 - (recon[:, None] if self._one else recon)).reshape(P, -1)
        self.width = self.columns.shape[1]

    def finish(self, blended: np.ndarray) -> np.ndarray:
        """Predicted profiles from blended rows (N, width) of :attr:`columns`: (N, b) for a
        (P, b) table, (N, k, b) for a (P, k, b) one."""
        n, k, b = len(blended), self.k, self.b
        kb = k * b
        if n == 1:
            _, fp, x = self._stack_one
            xp = blended[0, kb + k:]
        else:
            shift, fp, x = _stacking(n * k, self._L1, b)
            xp = (blended[:, kb + k:] + shift[::k]).ravel()       # row r: a further r k (b + 1)
        C = _interp(x, xp, fp).reshape(n, k, b + 1)
        out = np.subtract(C[:, :, 1:], C[:, :, :-1])
        out *= blended[:, kb:kb + k, None]
        out += blended[:, :kb].reshape(n, k, b)
        return out[:, 0] if self._one else out
