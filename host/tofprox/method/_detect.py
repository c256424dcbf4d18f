# SPDX-License-Identifier: MIT
"""The detector: raw histogram + joint state -> closest unknown object (or none).

Per frame (paper §IV): calibration offset -> ambient removal + L1 normalisation over the
preprocessing window -> trim -> expected mean/variance at q by barycentric interpolation ->
per-bin likelihood ``p_i = exp(-(h_i - mu_i)² / (2 var_i))`` with ``var = max(V_q, floor)`` ->
flags ``p < t`` -> segments of >= c contiguous flagged bins -> peak of h in each -> distance.
A joint state outside the sampled range gives ``out_of_range=True`` and no result for that frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from tofprox.errors import ConfigError
from tofprox.method._calibration import Calibration
from tofprox.method._interpolate import blend
from tofprox.method._model import ReferenceModel
from tofprox.method._params import N_BINS, DetectionParams
from tofprox.method._peaks import subbin_peaks
from tofprox.method._preprocess import kde_mode_1d, remove_ambient
from tofprox.method._validate import InvalidInputError, as_histograms, as_joint_states

__all__ = ["Segment", "Detection", "DetectionBatch", "Detector"]

_FALSE = np.zeros(1, dtype=bool)


class Segment(NamedTuple):
    """One detected object: a run of flagged bins (inclusive absolute bins) and its peak."""

    first_bin: int
    last_bin: int
    peak_bin: int          # integer argmax of h in the segment (absolute bin)
    distance_m: float      # from peak_position through the bin->distance map
    peak_position: float   # sub-bin peak (== peak_bin when subbin_peak="none")


@dataclass(frozen=True)
class Detection:
    """The result for one frame.

    Attributes
    ----------
    distance_m : distance to the closest detected object in m, or None.
    segments : all detections, nearest first.
    p : (b,) per-bin likelihood over the detection bins (NaN if out of range).
    first_bin : absolute bin of ``p[0]``.
    out_of_range : q lay outside the model's sampled range; no result.
    """

    distance_m: float | None
    segments: tuple[Segment, ...]
    p: np.ndarray
    first_bin: int
    out_of_range: bool = False

    @property
    def detected(self) -> bool:
        return self.distance_m is not None


@dataclass(frozen=True)
class DetectionBatch:
    """Results for N frames as arrays (index it for a :class:`Detection`).

    Attributes
    ----------
    distance_m : (N,) closest distance in m, NaN where nothing was detected or out of range.
    out_of_range : (N,) bool.
    p : (N, b) per-bin likelihoods (NaN rows where out of range).
    segments : N tuples of :class:`Segment`, nearest first.
    first_bin : absolute bin of ``p[:, 0]``.
    """

    distance_m: np.ndarray
    out_of_range: np.ndarray
    p: np.ndarray
    segments: list
    first_bin: int

    def __len__(self) -> int:
        return len(self.distance_m)

    def __getitem__(self, i: int) -> Detection:
        d = self.distance_m[i]
        return Detection(None if np.isnan(d) else float(d), self.segments[i], self.p[i],
                         self.first_bin, bool(self.out_of_range[i]))

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @property
    def detected(self) -> np.ndarray:
        return ~np.isnan(self.distance_m)


class Detector:
    """Detect unknown objects in histograms given a reference model.

    Parameters
    ----------
    model : ReferenceModel built with the same preprocessing as ``params``.
    params : DetectionParams (defaults = paper).
    calibration : the current power cycle's Calibration; required unless ``params.calibrate``
        is False.

    Raises
    ------
    ConfigError
        If params and model disagree (preprocessing, window, trim outside the model's bins), or
        calibration is on but none is given.
    """

    def __init__(self, model: ReferenceModel, params: DetectionParams | None = None,
                 calibration: Calibration | None = None) -> None:
        params = params or DetectionParams()
        built = model.preprocessing
        if bool(built["preprocess"]) != params.preprocess or (
                params.preprocess and float(built["kde_sigma"]) != params.kde_sigma):
            raise ConfigError(f"the model was built with preprocessing {built}, the parameters ask for "
                              f"preprocess={params.preprocess}, kde_sigma={params.kde_sigma}",
                              "rebuild the model with the same DetectionParams (e.g. for an ablation)")
        if tuple(model.bins) != tuple(params.window):
            raise ConfigError(f"the model covers bins {model.bins}, the parameters' window is {params.window}",
                              "use the window the model was built with")
        if params.calibrate and calibration is None:
            raise ConfigError("calibration is on but no Calibration was given",
                              "run `tofprox calibrate` (or pass params with calibrate=False)")
        self.model = model
        self.params = params
        self.calibration = calibration if params.calibrate else None
        self._interp = model.interpolator(params.interpolation)
        self._locate_one = getattr(self._interp, "locate_one", None)
        w0 = params.window[0]
        t0, t1 = params.detection_bins
        self._first = t0
        self._cols = slice(t0 - w0, t1 - w0 + 1)
        self._M = np.ascontiguousarray(model.M[:, self._cols])
        self._V = np.ascontiguousarray(model.V[:, self._cols])
        scale = model.scale_counts if params.preprocess else 1.0
        self.variance_floor = params.variance_floor_counts2 / (scale * scale)
        self._h_calib = None if self.calibration is None else self.calibration.h_calib

    # --------------------------------------------------------------------- public
    def detect(self, hist, q, boot_counter: int | None = None) -> Detection | DetectionBatch:
        """Detect in one frame ((128,) + (6,)/(n,)) or a batch ((N, 128) + (N, 6)/(N, n)).

        ``hist`` holds full raw 128-bin histograms (counts); q joint angles in rad. With
        ``boot_counter`` given, frames from another power cycle than the calibration are refused.
        """
        if self.calibration is not None:
            self.calibration.check_boot(boot_counter)
        H, single = as_histograms(hist, N_BINS)
        Q, q_single = as_joint_states(q, self.model.joint_indices, n_rows=len(H))
        if single and q_single:
            return self._detect_one(H[0], Q)
        return self._detect_batch(H, Q)

    def likelihood(self, hist, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, h, inside)``: per-bin likelihood and processed histogram over the detection bins.

        Shapes (N, b), (N, b), (N,); rows outside the sampled range hold NaN.
        """
        H, _ = as_histograms(hist, N_BINS)
        Q, _ = as_joint_states(q, self.model.joint_indices, n_rows=len(H))
        X = self._process(H)
        p, inside = self._p(X[:, self._cols], Q)
        return p, X[:, self._cols], inside

    # --------------------------------------------------------------------- steps
    def _process(self, H: np.ndarray) -> np.ndarray:
        """Calibrate, cut to the window, remove ambient and normalise: (N, w)."""
        if self._h_calib is not None:
            H = H + self._h_calib
        w0, w1 = self.params.window
        X = H[:, w0:w1 + 1]
        if self.params.preprocess:
            X = remove_ambient(X, self.params.kde_sigma)[0]
        return X

    def _p(self, T: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vertices, weights, inside = self._interp.locate(Q)
        mu = blend(self._M, vertices, weights)
        var = np.maximum(blend(self._V, vertices, weights), self.variance_floor)
        d = T - mu
        p = np.exp(-(d * d) / (2.0 * var))
        p[~inside] = np.nan
        return p, inside

    def _detect_one(self, h: np.ndarray, q: np.ndarray) -> Detection:
        """Single-frame fast path: the same steps as the batch, with few numpy calls."""
        if self._h_calib is not None:
            h = h + self._h_calib
        w0, w1 = self.params.window
        x = h[w0:w1 + 1]
        if self.params.preprocess:
            x = x - kde_mode_1d(x, self.params.kde_sigma)
            l1 = float(np.abs(x).sum())
            if not l1 > 0:
                raise InvalidInputError("the histogram is flat: nothing left after ambient removal",
                                        "check the sensor output, or disable preprocessing")
            x = x / l1
        t = x[self._cols]
        if self._locate_one is not None:
            found = self._locate_one(q[0])
        else:
            vertices, weights, inside = self._interp.locate(q)
            found = (vertices[0], weights[0]) if inside[0] else None
        if found is None:
            return Detection(None, (), np.full(t.size, np.nan), self._first, True)
        vertices, w = found
        mu = w @ self._M[vertices]
        var = np.maximum(w @ self._V[vertices], self.variance_floor)
        d = t - mu
        p = np.exp(-(d * d) / (2.0 * var))
        flags = p < self.params.t
        if not flags.any():
            return Detection(None, (), p, self._first, False)
        return Detection(*self._segments_one(x, t, flags), p, self._first, False)

    def _segments_one(self, x: np.ndarray, t: np.ndarray, flags: np.ndarray) -> tuple[float | None, tuple]:
        """``(closest distance, segments nearest first)`` of one frame (same rules as the batch)."""
        edges = np.flatnonzero(np.diff(np.concatenate((_FALSE, flags, _FALSE)).view(np.int8))).tolist()
        found = [(s, e) for s, e in zip(edges[0::2], edges[1::2]) if e - s >= self.params.c]
        if not found:
            return None, ()
        peaks = [int(t[s:e].argmax()) + s for s, e in found]
        w_off = self._cols.start or 0
        if self.params.subbin_peak == "none":
            pos = [float(pc + self._first) for pc in peaks]
        else:
            w_cols = np.array(peaks) + w_off
            pos = (subbin_peaks(x[None, :], np.zeros(len(peaks), dtype=np.intp), w_cols,
                                self.params.subbin_peak) - w_off + self._first).tolist()
        to_m = self.params.bin_to_distance.distance_m
        segs = sorted((Segment(s + self._first, e - 1 + self._first, pc + self._first, float(to_m(ps)), ps)
                       for (s, e), pc, ps in zip(found, peaks, pos)), key=lambda seg: seg.distance_m)
        return segs[0].distance_m, tuple(segs)

    def _detect_batch(self, H: np.ndarray, Q: np.ndarray) -> DetectionBatch:
        X = self._process(H)
        T = X[:, self._cols]
        p, inside = self._p(T, Q)
        return self._segments(X, T, p, inside)

    def _segments(self, X: np.ndarray, T: np.ndarray, p: np.ndarray, inside: np.ndarray) -> DetectionBatch:
        H = X
        flags = (p < self.params.t) & inside[:, None]
        rows, starts, ends = _runs(flags, self.params.c)
        distance = np.full(len(H), np.nan)
        segments: list = [()] * len(H)
        if len(rows):
            peak_cols = np.array([T[r, s:e].argmax() + s for r, s, e in zip(rows, starts, ends)])
            w_cols = peak_cols + (self._cols.start or 0)
            pos = subbin_peaks(X, rows, w_cols, self.params.subbin_peak) - w_cols + peak_cols + self._first
            dist = self.params.bin_to_distance.distance_m(pos)
            per_row: dict = {}
            for r, s, e, pc, ps, d in zip(rows.tolist(), starts.tolist(), ends.tolist(),
                                          peak_cols.tolist(), pos.tolist(), dist.tolist()):
                per_row.setdefault(r, []).append(
                    Segment(s + self._first, e - 1 + self._first, pc + self._first, d, ps))
            for r, segs in per_row.items():
                segs.sort(key=lambda seg: seg.distance_m)
                segments[r] = tuple(segs)
                distance[r] = segs[0].distance_m
        return DetectionBatch(distance, ~inside, p, segments, self._first)


def _runs(flags: np.ndarray, min_len: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Runs of True of length >= min_len per row: (row, start col, end col exclusive)."""
    n = flags.shape[0]
    padded = np.zeros((n, flags.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = flags
    edges = np.diff(padded, axis=1)
    r_start, c_start = np.nonzero(edges == 1)
    _, c_end = np.nonzero(edges == -1)
    keep = (c_end - c_start) >= min_len
    return r_start[keep], c_start[keep], c_end[keep]
