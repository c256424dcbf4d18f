# SPDX-License-Identifier: MIT
"""The distance step on its own, and fitting the bin->distance map from targets at known distances.

``peak_positions`` is the paper's distance step without a reference model (for targets in free
space, e.g. the planar set): ambient removal -> trim -> peak of h -> (sub-bin) bin index.
``fit_bin_distance`` fits ``distance = a * bin + b`` by least squares and
``cross_validate_bin_distance`` reports its k-fold held-out error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tofprox.errors import ConfigError
from tofprox.method._params import N_BINS, BinDistanceMap, DetectionParams
from tofprox.method._peaks import subbin_peaks
from tofprox.method._preprocess import remove_ambient
from tofprox.method._validate import InvalidInputError, as_histograms

__all__ = ["peak_positions", "fit_bin_distance", "cross_validate_bin_distance", "DistanceFitReport"]


def peak_positions(hists, params: DetectionParams | None = None, subbin_peak: str | None = None) -> np.ndarray:
    """Absolute (fractional) bin of the highest bin of each preprocessed, trimmed histogram.

    Parameters
    ----------
    hists : (128,) or (N, 128) raw counts.
    params : window, trim, preprocessing and KDE bandwidth (calibration is not applied).
    subbin_peak : overrides ``params.subbin_peak`` ("none", "parabolic", "spline").

    Returns
    -------
    (N,) float64 bin positions (absolute, 0-based of 128).
    """
    params = params or DetectionParams()
    H, _ = as_histograms(hists, N_BINS)
    w0, w1 = params.window
    X = H[:, w0:w1 + 1]
    if params.preprocess:
        X = remove_ambient(X, params.kde_sigma)[0]
    t0, t1 = params.detection_bins
    cols = np.argmax(X[:, t0 - w0:t1 - w0 + 1], axis=1) + (t0 - w0)
    rows = np.arange(len(X))
    pos = subbin_peaks(X, rows, cols, subbin_peak or params.subbin_peak)
    return pos + w0


def fit_bin_distance(bins, distances_m, slope_m_per_bin: float | None = None) -> BinDistanceMap:
    """Least-squares affine map ``distance_m = slope * bin + intercept`` from pairs (bin, metres);
    with ``slope_m_per_bin`` given, only the intercept is fitted (a shared slope)."""
    b = np.asarray(bins, dtype=np.float64).ravel()
    d = np.asarray(distances_m, dtype=np.float64).ravel()
    if b.shape != d.shape or len(b) < 2 or np.ptp(b) == 0:
        raise InvalidInputError(f"need >= 2 pairs of (bin, distance) with distinct bins, got {b.shape} and {d.shape}",
                                "capture targets at several distances")
    if slope_m_per_bin is not None:
        return BinDistanceMap(float(slope_m_per_bin), float(np.mean(d - slope_m_per_bin * b)))
    A = np.stack([b, np.ones_like(b)], axis=1)
    (slope, intercept), *_ = np.linalg.lstsq(A, d, rcond=None)
    return BinDistanceMap(float(slope), float(intercept))


@dataclass(frozen=True)
class DistanceFitReport:
    """A fitted bin->distance map and its k-fold cross-validated error.

    Attributes
    ----------
    mapping : the map fitted on all pairs.
    fold_mae_m : (k,) held-out mean absolute error per fold, m.
    mae_m, rmse_m, bias_m : over all held-out predictions, m (bias = mean(pred - truth)).
    """

    mapping: BinDistanceMap
    fold_mae_m: np.ndarray
    mae_m: float
    rmse_m: float
    bias_m: float

    def __str__(self) -> str:
        return (f"distance = {self.mapping.slope_m_per_bin:.6f} m/bin * bin {self.mapping.intercept_m:+.5f} m; "
                f"{len(self.fold_mae_m)}-fold CV: MAE {self.mae_m * 1e3:.2f} mm, "
                f"RMSE {self.rmse_m * 1e3:.2f} mm, bias {self.bias_m * 1e3:+.2f} mm")


def cross_validate_bin_distance(bins, distances_m, k: int = 5, rng: np.random.Generator | None = None,
                                slope_m_per_bin: float | None = None) -> DistanceFitReport:
    """Fit the map and estimate its error by k-fold cross-validation.

    Folds are a random permutation (``rng``) if given, else interleaved (pair i goes to fold i % k),
    which keeps every fold spread over the whole distance range. ``slope_m_per_bin``: fit the
    intercept only (:func:`fit_bin_distance`).
    """
    b = np.asarray(bins, dtype=np.float64).ravel()
    d = np.asarray(distances_m, dtype=np.float64).ravel()
    if int(k) != k or k < 2 or len(b) < 2 * k:
        raise ConfigError(f"k-fold CV needs integer k >= 2 and >= 2k pairs, got k={k}, {len(b)} pairs")
    order = rng.permutation(len(b)) if rng is not None else np.arange(len(b))
    folds = [order[i::k] for i in range(k)]
    pred = np.empty_like(d)
    fold_mae = []
    for test in folds:
        train = np.setdiff1d(order, test)
        m = fit_bin_distance(b[train], d[train], slope_m_per_bin)
        pred[test] = m.distance_m(b[test])
        fold_mae.append(float(np.abs(pred[test] - d[test]).mean()))
    err = pred - d
    return DistanceFitReport(fit_bin_distance(b, d, slope_m_per_bin), np.array(fold_mae), float(np.abs(err).mean()),
                             float(np.sqrt((err ** 2).mean())), float(err.mean()))
