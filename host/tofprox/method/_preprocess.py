"""Histogram preprocessing: KDE-mode ambient (DC) estimate, subtraction, L1 normalisation.

The DC offset of a histogram h is ``argmax_x sum_i N(x; h_i, sigma)`` (paper eq. 1). It is found
as the global maximum of the kernel density, not by mean-shift from a seed (mean-shift from the
median stops at the wrong plateau in half of real histograms, sensor-model.md §9). Two searches
share the same kind of provable search interval (a lower bound F0 of the maximum density, then
``f(x) <= #{i : |h_i - x| < r} + n·exp(-r²/2σ²)``):

* :func:`kde_mode_1d` (``_kde_single.py``), one histogram with ~30 numpy calls, any spread: the
  single-frame path of both detectors.
* :func:`kde_mode` -> ``_kde_batch.kde_mode_sorted``, many histograms: a float32 grid by
  recurrence, candidate cells with an error bound, Halley/Newton refinement on a flat candidate
  list; the rows it cannot certify (sparse, or not converged) go to :func:`kde_mode_1d`.

Both agree with a brute-force 0.001-count search: the density at the result is within 1e-6
(relative) of the brute-force maximum (tests/method/test_kde_*.py, test_preprocess.py).
"""

from __future__ import annotations

import numpy as np

from tofprox.method._kde_batch import kde_mode_sorted
from tofprox.method._kde_single import kde_mode_1d
from tofprox.method._validate import InvalidInputError

__all__ = ["kde_density", "kde_mode", "kde_mode_1d", "remove_ambient"]


def kde_density(x, values, sigma: float) -> np.ndarray:
    """Unnormalised kernel density ``sum_i exp(-(x - h_i)² / 2σ²)`` in float64 (for tests/plots).

    Parameters
    ----------
    x : (..., K) candidate offsets in counts, broadcast against ``values`` rows.
    values : (..., n) histogram counts.
    """
    x = np.asarray(x, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    d = x[..., :, None] - values[..., None, :]
    return np.exp(-(d * d) / (2.0 * sigma * sigma)).sum(axis=-1)


def kde_mode(values, sigma: float = 5.0) -> np.ndarray | float:
    """Global maximum of the kernel density of each row of ``values`` (the ambient DC, counts).

    Parameters
    ----------
    values : (n,) or (N, n) array of counts (one histogram window per row).
    sigma : kernel bandwidth in counts.

    Returns
    -------
    float or (N,) float64 array of DC offsets in counts.

    Examples
    --------
    >>> round(float(kde_mode([10, 10, 11, 9, 500, 10], sigma=5.0)), 3)
    10.0
    """
    v = np.asarray(values, dtype=np.float64)
    single = v.ndim == 1
    if single:
        v = v[None, :]
    if v.ndim != 2 or v.shape[1] == 0:
        raise InvalidInputError(f"kde_mode needs (n,) or (N, n) values with n >= 1, got {np.shape(values)}")
    if not np.isfinite(v).all():
        raise InvalidInputError("kde_mode values contain NaN or infinite counts",
                                "pass finite photon counts (check the histogram source)")
    out = kde_mode_sorted(np.sort(v, axis=1), float(sigma))
    return float(out[0]) if single else out


def remove_ambient(window, sigma: float = 5.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Subtract the KDE-mode DC and L1-normalise (paper eqs. 1-2), row by row.

    Parameters
    ----------
    window : (N, w) float64 counts over the preprocessing window.

    Returns
    -------
    normalised : (N, w) offset-free histograms with unit L1 norm (dimensionless).
    offset : (N,) DC offsets in counts.
    l1 : (N,) L1 norms of the offset-free histograms, in counts.

    Raises
    ------
    InvalidInputError
        If a histogram is flat (all bins equal): nothing is left after DC removal to normalise.
    """
    flat = window.max(axis=1) == window.min(axis=1)
    if flat.any():
        raise InvalidInputError(f"histogram rows {np.flatnonzero(flat)[:10].tolist()} are flat: nothing "
                                "left after ambient removal, cannot L1-normalise",
                                "check the sensor output (all bins equal), or disable preprocessing")
    offset = np.atleast_1d(kde_mode(window, sigma))
    centred = window - offset[:, None]
    l1 = np.abs(centred).sum(axis=1)
    return centred / l1[:, None], offset, l1
