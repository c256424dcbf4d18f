# SPDX-License-Identifier: MIT
"""The expected histogram of tofprox's detector: mean and variance at q over the detection bins.

* Linear: the paper's barycentric blend of the node means M and variances V.
* Displacement (``displacement``): the 1-D optimal-transport blend (:mod:`._displacement`) where
  it predicts better. Transport is right for a return that moves and wrong for one that appears
  or fades between nodes (it moves mass from one return into another), so each node carries a
  weight ``alpha_v`` in {0, 1}: 1 where leaving the node out and predicting it by displacement
  errs less (summed over bins) than the linear blend. At q the prediction is
  ``lin + a (disp - lin)`` with ``a`` the blend of the vertices' alphas. A cross-validated
  choice between two interpolants, no parameter; exact at the nodes either way.
* Interpolation-error variance (``interpolation_variance``): the chosen interpolant's
  leave-one-out error E per node (:mod:`._loo`), added as ``g(w) * blend(E)``.

Everything per node goes into one table whose rows :func:`~._interpolate.blend` mixes in one
gather: ``[M, V | transport columns of (M, V), alpha | E]`` (only the parts in use).
"""

from __future__ import annotations

import numpy as np

from tofprox.method._displacement import DisplacementTable
from tofprox.method._interpolate import blend
from tofprox.method._loo import loo_error_grid, loo_error_scattered, loo_neighbours

__all__ = ["ExpectedTable"]


class ExpectedTable:
    """Per-node table and the step from blended rows to (mu, var).

    Parameters
    ----------
    M, V : (P, b) node means and variances over the detection bins.
    n_frames : (P,) frames per node.
    J : (P, d) node joint values, rad; ``count`` the grid's nodes per axis or None (scattered).
    displacement, interpolation_variance : the features.
    levels : quantile levels of the displacement tables.
    """

    def __init__(self, M, V, n_frames, J, count, displacement: bool, interpolation_variance: bool,
                 levels: int) -> None:
        b = M.shape[1]
        self.b = b
        self.disp = None            # DisplacementTable of (mean, variance), or None
        self.alpha = None
        E = None
        if displacement or interpolation_variance:
            hood = loo_neighbours(J) if count is None else None     # shared by both interpolants
            e_lin = _loo(M, V, n_frames, J, count, hood, lambda v, w: blend(M, v, w))
            E = e_lin
        if displacement:
            self.disp = DisplacementTable(np.stack([M, V], axis=1), levels)
            e_disp = _loo(M, V, n_frames, J, count, hood,
                          lambda v, w: self.disp.finish(blend(self.disp.columns, v, w))[:, 0])
            self.alpha = (e_disp.sum(axis=1) < e_lin.sum(axis=1)).astype(np.float64)
            E = np.where(self.alpha[:, None] > 0, e_disp, e_lin)
        self.loo_error = E if interpolation_variance else None
        # The columns the blend needs. Where every node chose one interpolant, a is 0 or
        # sum(w) = 1 (to rounding) everywhere: that interpolant alone, without the blend (and
        # without the other's columns, which keeps the per-frame gather small).
        share = None if self.alpha is None else float(self.alpha.mean())
        use_lin = share is None or share < 1.0
        use_tr = share is not None and share > 0.0
        parts, k = [], 0
        self._lin = self._tr = self._a = self._e = None
        if use_lin:
            parts += [M, V]
            self._lin, k = slice(0, 2 * b), 2 * b
        if use_tr:
            parts.append(self.disp.columns)
            self._tr, k = slice(k, k + self.disp.width), k + self.disp.width
        if use_lin and use_tr:
            parts.append(self.alpha[:, None])
            self._a, k = k, k + 1
        if self.loo_error is not None:
            parts.append(self.loo_error)
            self._e = slice(k, k + b)
        self.table = np.ascontiguousarray(np.concatenate(parts, axis=1))

    def finish(self, blended: np.ndarray, g) -> np.ndarray:
        """``[mu, var]`` (N, 2, b) from blended table rows (N, width).

        ``g``: the error weights :func:`~._loo.error_weight` of the rows' barycentric weights,
        (N, 1) or a float (one row); unused without ``interpolation_variance``.
        """
        n = len(blended)
        if self._lin is None:                                 # transport everywhere
            out = self.disp.finish(blended[:, self._tr])
        elif self._tr is None:                                # the linear blend of M and V
            out = blended[:, self._lin].reshape(n, 2, self.b).copy()
        else:                                                 # lin + a (transport - lin)
            lin = blended[:, self._lin].reshape(n, 2, self.b)
            out = self.disp.finish(blended[:, self._tr])
            out -= lin
            out *= blended[:, self._a, None, None]
            out += lin
        if self._e is not None:
            out[:, 1] += g * blended[:, self._e]
        return out


def _loo(M, V, n_frames, J, count, hood, predict_mean):
    """Leave-one-out squared error per node (grid: neighbours along each axis; else Delaunay)."""
    def predict(vertices, weights, rows):
        return predict_mean(vertices, weights)

    if count is not None:
        return loo_error_grid(M, V, n_frames, count, predict)
    return loo_error_scattered(J, M, V, n_frames, predict, hood)
