# SPDX-License-Identifier: MIT
"""tofprox's own detector: the paper's pipeline with the features of :class:`TofproxParams`.

Per frame: calibration offset -> KDE ambient removal + L1 normalisation (as the paper) -> trim ->
expected mean and variance at q (displacement interpolation, plus the leave-one-out
interpolation error and the frame's extra ambient shot noise in the variance) -> per-bin
likelihood ``p = exp(-(h - mu)² / (2 var))`` -> runs of >= c bins with ``p < t`` -> object
positions from the peak of the excess (split runs), refined between bins (3-point Gaussian,
:func:`~tofprox.method._excess.subbin_position`) -> distance (planar map fitted with the same
estimator, or the paper map).

With every feature off it computes the paper's method (same flags and distances as
:class:`~tofprox.method.Detector` up to floating-point rounding; tests/method/test_tofprox_detect.py).
A batch takes one vectorised path; one frame a short path with few numpy calls that shares the
batch's segment step (tests/method/test_tofprox_detect.py checks they agree).
"""

from __future__ import annotations

import math
from operator import itemgetter

import numpy as np

from tofprox.method._calibration import Calibration
from tofprox.method._detect import _run_argmax, check_setup
from tofprox.method._expected import ExpectedTable
from tofprox.method._excess import runs_of, split_run, subbin_position, z_threshold
from tofprox.method._interpolate import blend_into
from tofprox.method._loo import error_weight
from tofprox.method._model import ReferenceModel
from tofprox.method._params import N_BINS
from tofprox.method._peaks import subbin_peaks
from tofprox.method._preprocess import kde_mode, kde_mode_1d, remove_ambient
from tofprox.method._results import Detection, DetectionBatch, Segment, SegmentTable, _new_detection
from tofprox.method._tofprox_params import TofproxParams, detection_zone
from tofprox.method._validate import (InvalidInputError, as_histogram, as_histograms, as_joint_states,
                                      joint_state_values)

__all__ = ["TofproxDetector"]

#: The sort key of segments: their distance_m.
_distance_of = itemgetter(3)

#: Rows per block of the expected-histogram step (its gather, ~4 x 600 floats per row, stays in
#: L2 cache).
_BLOCK_ROWS = 128

#: E|N(0, 1)|, the mean absolute value of unit Gaussian noise.
_SQRT_2_PI = math.sqrt(2.0 / math.pi)


class TofproxDetector:
    """Detect unknown objects with tofprox's detector (see :class:`TofproxParams`).

    Parameters
    ----------
    model : ReferenceModel built with the preprocessing of ``params.base``.
    params : TofproxParams (default: every feature on).
    calibration : the power cycle's Calibration; required unless ``params.base.calibrate`` is off.

    Attributes
    ----------
    loo_error : (P, b) squared leave-one-out interpolation error per node over the detection bins
        (normalised units²), or None when ``interpolation_variance`` is off.
    """

    def __init__(self, model: ReferenceModel, params: TofproxParams | None = None,
                 calibration: Calibration | None = None) -> None:
        params = params or TofproxParams()
        base = params.base
        check_setup(model, base, calibration)
        self.model, self.params = model, params
        self.calibration = calibration if base.calibrate else None
        self._interp = model.interpolator(base.interpolation)
        self._locate_one = getattr(self._interp, "locate_one", None)
        self._min_run = b"\x01" * int(base.c)
        w0 = base.window[0]
        t0, t1 = base.detection_bins
        self._first, self._b = t0, t1 - t0 + 1
        self._cols = slice(t0 - w0, t1 - w0 + 1)
        self._window = slice(base.window[0], base.window[1] + 1)
        scale = model.scale_counts if base.preprocess else 1.0
        self.variance_floor = base.variance_floor_counts2 / (scale * scale)
        self._z = z_threshold(base.t)
        self.zone = detection_zone(model, params.zone)
        self._to_m = params.distance_map(self.zone).distance_m
        self._peak_method = params.peak_method
        self._calib_w = None if self.calibration is None else self.calibration.h_calib[self._window]

        grid_count = (model.grid.count if model.grid is not None and self._interp.method != "delaunay"
                      else None)
        self._exp = ExpectedTable(model.M[:, self._cols], model.V[:, self._cols], model.n_frames,
                                  model.J, grid_count, params.displacement,
                                  params.interpolation_variance, params.levels)
        self._table = self._exp.table
        self.loo_error = self._exp.loo_error
        # Ambient (DC) level of the reference sweep in counts, at J_1 as the calibration sees it.
        self._dc_ref = float(kde_mode(model.m1_raw[self._window], base.kde_sigma)) if base.preprocess else 0.0
        self._sd_ref = math.sqrt(max(self._dc_ref, 0.0))

    # ----------------------------------------------------------------- public
    def with_thresholds(self, t: float, c: int) -> "TofproxDetector":
        """The same detector at another (t, c), sharing the model's expected-histogram tables
        (their construction, ~0.5 s on the full grid, does not depend on t or c). Detections
        equal a detector built with those t and c (tests/evaluate/test_zones.py)."""
        from copy import copy
        from dataclasses import replace

        new = copy(self)
        new.params = replace(self.params, base=replace(self.params.base, t=t, c=c))
        new._min_run = b"\x01" * int(c)
        new._z = z_threshold(t)
        return new

    def detect(self, hist, q, boot_counter: int | None = None):
        """Detect in one frame ((128,) + (6,)/(n,)) -> Detection, or a batch ((N, 128) + (N, 6)
        or (N, n)) -> DetectionBatch. Raw counts, joint angles in rad."""
        if self.calibration is not None:
            self.calibration.check_boot(boot_counter)
        h = as_histogram(hist, N_BINS)
        if h is not None:
            if self._locate_one is not None:
                qv = joint_state_values(q, self.model.joint_indices)
                if qv is not None:
                    return self._detect_one(h, qv)
            Q, _ = as_joint_states(q, self.model.joint_indices, n_rows=1)
            return self._detect(h[None, :], Q, single=True)[0]
        H, _ = as_histograms(hist, N_BINS)
        Q, _ = as_joint_states(q, self.model.joint_indices, n_rows=len(H))
        return self._detect(H, Q, single=False)

    def expected(self, hist, q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(h, mu, var, inside)`` over the detection bins for raw frames H (N, 128) at Q:
        the processed frames and the expected mean and variance the likelihood uses."""
        H, _ = as_histograms(hist, N_BINS)
        Q, _ = as_joint_states(q, self.model.joint_indices, n_rows=len(H))
        X, dc, l1 = self._process(H, single=False)
        mu, var, inside = self._expected(Q, dc, l1, self._extra_l1(X, dc, l1))
        return X[:, self._cols], mu, var, inside

    def likelihood(self, hist, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, h, inside)`` as :meth:`Detector.likelihood`: per-bin likelihood and processed
        histogram over the detection bins, (N, b), (N, b), (N,); NaN rows outside the range."""
        h, mu, var, inside = self.expected(hist, q)
        d = h - mu
        p = np.exp(-(d * d) / (2.0 * var))
        p[~inside] = np.nan
        return p, h, inside

    # ----------------------------------------------------------------- steps
    def _process(self, H: np.ndarray, single: bool):
        """``(X (N, w), dc (N,), l1 (N,))``: calibrated, offset-free, normalised window."""
        X = H[:, self._window]
        if self._calib_w is not None:
            X = X + self._calib_w
        if not self.params.base.preprocess:
            n = len(X)
            return X.astype(np.float64), np.zeros(n), np.ones(n)
        if single:
            dc = np.array([kde_mode_1d(X[0], self.params.base.kde_sigma)])
            Xc = X - dc[:, None]
            l1 = np.abs(Xc).sum(axis=1)
            if not l1[0] > 0:
                raise InvalidInputError("the histogram is flat: nothing left after ambient removal",
                                        "check the sensor output, or disable preprocessing")
            return Xc / l1[:, None], dc, l1
        return remove_ambient(X, self.params.base.kde_sigma)

    def _extra_l1(self, X: np.ndarray, dc: np.ndarray, l1: np.ndarray) -> np.ndarray | None:
        """(N,) share of each frame's L1 norm that is shot noise of ambient beyond the reference's.

        A bin without signal adds ``E|N(0, dc)| = sqrt(2 dc / pi)`` counts to the L1 norm, so a
        frame under brighter ambient is divided by a larger norm and every return looks weaker.
        Background bins are the frame's bins within 2 sqrt(dc) of the DC level.
        """
        if not (self.params.ambient_normalisation and self.params.base.preprocess):
            return None
        sd = np.sqrt(np.maximum(dc, 0.0))
        n_bg = (np.abs(X) * l1[:, None] < 2.0 * sd[:, None]).sum(axis=1)
        extra = n_bg * _SQRT_2_PI * np.maximum(sd - self._sd_ref, 0.0)
        return np.minimum(extra / l1, 0.5)

    def _extra_l1_one(self, ac: np.ndarray, dc: float, l1: float) -> float:
        """:meth:`_extra_l1` of one frame from its offset-free window's absolute counts ac (w,),
        its dc and l1 (counts)."""
        sd = math.sqrt(max(dc, 0.0))
        n_bg = int(np.count_nonzero(ac < 2.0 * sd))
        return min(n_bg * _SQRT_2_PI * max(sd - self._sd_ref, 0.0) / l1, 0.5)

    def _expected(self, Q: np.ndarray, dc: np.ndarray, l1: np.ndarray, extra: np.ndarray | None = None):
        """``(mu, var, inside)`` (N, b), (N, b), (N,) at joint states Q, in blocks of rows whose
        temporaries stay in cache (the table rows are ~600 floats wide)."""
        vertices, weights, inside = self._interp.locate(Q)
        n, b = len(Q), self._b
        mu, var = np.empty((n, b)), np.empty((n, b))
        blk = min(n, _BLOCK_ROWS)
        blended = np.empty((blk, self._table.shape[1]))
        work = np.empty((blk * vertices.shape[1], self._table.shape[1]))
        amb = None
        if self.params.ambient_variance and self.params.base.preprocess:
            # Poisson: the extra DC of dc - dc_ref counts per bin adds that many counts² of
            # variance, (dc - dc_ref) / l1² in the normalised units of h.
            amb = (np.maximum(dc - self._dc_ref, 0.0) / (l1 * l1))[:, None]
        for r0 in range(0, n, blk):
            sl = slice(r0, min(n, r0 + blk))
            k = sl.stop - r0
            rows = blend_into(self._table, vertices[sl], weights[sl], blended[:k], work)
            mv = self._exp.finish(rows, error_weight(weights[sl])[:, None])
            m, v = mv[:, 0], mv[:, 1]
            if extra is not None:
                m *= (1.0 - extra[sl])[:, None]
            if amb is not None:
                v += amb[sl]
            mu[sl] = m
            np.maximum(v, self.variance_floor, out=var[sl])
        return mu, var, inside

    def _detect_one(self, h: np.ndarray, qv: list[float]) -> Detection:
        """One frame with few numpy calls; frames with a run of >= c flagged bins finish through
        the batch's segment step (same numbers)."""
        found = self._locate_one(qv)
        if found is None:
            return _new_detection(None, (), np.full(self._b, np.nan), self._first, True)
        vertices, w = found
        x = h[self._window]
        if self._calib_w is not None:
            x = x + self._calib_w
        base = self.params.base
        if base.preprocess:
            dc = kde_mode_1d(x, base.kde_sigma)
            x = x - dc
            ac = np.abs(x)
            l1 = float(np.add.reduce(ac))
            if not l1 > 0:
                raise InvalidInputError("the histogram is flat: nothing left after ambient removal",
                                        "check the sensor output, or disable preprocessing")
            x /= l1
        t = x[self._cols]
        g = 0.5 * (1.0 - float(w.dot(w)))                  # error_weight of w
        mu, var = self._exp.finish(w.dot(self._table.take(vertices, 0))[None], g * g)[0]
        if base.preprocess and self.params.ambient_normalisation:
            mu *= 1.0 - self._extra_l1_one(ac, dc, l1)
        if base.preprocess and self.params.ambient_variance:
            var += max(dc - self._dc_ref, 0.0) / (l1 * l1)
        np.maximum(var, self.variance_floor, out=var)
        d = t - mu
        p = d * d
        p /= var * -2.0                      # = -(d²) / (2 var), bit for bit
        np.exp(p, out=p)
        flags = (p < base.t).tobytes()
        if self._min_run not in flags:
            return _new_detection(None, (), p, self._first, False)
        if self._peak_method not in ("none", "gaussian"):   # rare setting: the batch's step
            rows, starts, ends = runs_of((p < base.t)[None], base.c)
            batch = self._segments(x[None], t[None], d[None], var[None], p[None], np.ones(1, dtype=bool),
                                   rows, starts, ends)
            return _new_detection(float(batch.distance_m[0]), batch.segments[0], p, self._first, False)
        segs = self._segments_one(t, d, var, flags)
        return _new_detection(segs[0].distance_m, segs, p, self._first, False)

    def _segments_one(self, t: np.ndarray, d: np.ndarray, var: np.ndarray, flags: bytes) -> tuple:
        """Segments of one frame, nearest first, from its flags (one byte per bin, 1 = flagged,
        with at least one run of >= c): the batch's rules on Python lists."""
        find, min_run, c, b, first = flags.find, self._min_run, int(self.params.base.c), self._b, self._first
        excess = self.params.excess_peak
        tl = t.tolist()
        if excess:
            dl, sl = d.tolist(), np.sqrt(var).tolist()
        parts, shadows = [], []
        start = find(min_run)
        while start >= 0:
            end = find(b"\x00", start + c)
            if end < 0:
                end = b
            h = tl[start:end]
            if excess:
                found, positive = split_run(dl[start:end], h, sl[start:end], self._z)
                (parts if positive else shadows).extend((start + a, start + e, start + pk) for a, e, pk in found)
            else:
                parts.append((start, end - 1, start + max(range(end - start), key=h.__getitem__)))
            start = find(min_run, end + 1)
        to_m = self._to_m
        # The position is refined on what located the peak: the excess, or h for a shadow.
        src = None if self._peak_method != "gaussian" else (dl if excess and parts else tl)
        segs = []
        for a, e, pk in (parts or shadows):
            pos = (subbin_position(src, pk) if src is not None else pk) + first
            segs.append(Segment(a + first, e + first, pk + first, float(to_m(pos)), float(pos)))
        segs.sort(key=_distance_of)
        return tuple(segs)

    def _detect(self, H: np.ndarray, Q: np.ndarray, single: bool) -> DetectionBatch:
        X, dc, l1 = self._process(H, single)
        T = X[:, self._cols]
        mu, var, inside = self._expected(Q, dc, l1, self._extra_l1(X, dc, l1))
        d = T - mu
        p = np.exp(-(d * d) / (2.0 * var))
        if not inside.all():
            p[~inside] = np.nan
        flags = p < self.params.base.t
        flags[~inside] = False
        rows, starts, ends = runs_of(flags, self.params.base.c)
        return self._segments(X, T, d, var, p, inside, rows, starts, ends)

    def _segments(self, X, T, d, var, p, inside, rows, starts, ends) -> DetectionBatch:
        n, first = len(T), self._first
        excess = self.params.excess_peak
        # Simple runs (all of the paper's; with the excess rule those whose excess is positive
        # throughout with no interior dip) are one part with the peak at the run's argmax, found
        # for all at once; the others go through split_run one by one.
        simple = _simple_runs(d, rows, starts, ends) if excess else np.ones(len(rows), dtype=bool)
        peak_src = d if excess else T
        seg_rows = rows[simple].tolist()
        seg_first = starts[simple].tolist()
        seg_last = (ends[simple] - 1).tolist()
        seg_peak = (_run_argmax(peak_src, rows[simple], starts[simple], ends[simple]).tolist()
                    if simple.any() else [])
        z = self._z
        shadows: dict[int, list] = {}              # row -> shadow-only parts, kept if nothing else
        with_object = set(seg_rows) if excess else set()
        hard = np.flatnonzero(~simple)
        for r, s0, s1 in zip(rows[hard].tolist(), starts[hard].tolist(), ends[hard].tolist()):
            parts, positive = split_run(d[r, s0:s1].tolist(), T[r, s0:s1].tolist(),
                                        np.sqrt(var[r, s0:s1]).tolist(), z)
            if not positive:
                shadows.setdefault(r, []).append((s0 + parts[0][0], s0 + parts[0][1], s0 + parts[0][2]))
                continue
            with_object.add(r)
            for a, e, pk in parts:
                seg_rows.append(r)
                seg_first.append(s0 + a)
                seg_last.append(s0 + e)
                seg_peak.append(s0 + pk)
        n_positive = len(seg_rows)                 # the parts after these are shadows (peak of h)
        for r, parts in shadows.items():
            if r not in with_object:
                for a, e, pk in parts:
                    seg_rows.append(r)
                    seg_first.append(a)
                    seg_last.append(e)
                    seg_peak.append(pk)
        rows_a = np.array(seg_rows, dtype=np.intp)
        peak_cols = np.array(seg_peak, dtype=np.intp)
        method = self._peak_method
        if method == "none" or not len(rows_a):
            pos = peak_cols.astype(np.float64)
        else:
            # Sub-bin refinement of the peak of what located it: the excess or h.
            pos = subbin_peaks(peak_src, rows_a, peak_cols, method)
            if n_positive < len(rows_a):
                pos[n_positive:] = subbin_peaks(T, rows_a[n_positive:], peak_cols[n_positive:], method)
        pos = pos + first
        dist = np.asarray(self._to_m(pos), dtype=np.float64)
        order = np.lexsort((dist, rows_a))
        rows_a, dist, pos = rows_a[order], dist[order], pos[order]
        table = SegmentTable(rows_a, np.array(seg_first, dtype=np.intp)[order] + first,
                             np.array(seg_last, dtype=np.intp)[order] + first, peak_cols[order] + first,
                             dist, pos)
        distance = np.full(n, np.nan)
        if len(rows_a):
            lead = np.ones(len(rows_a), dtype=bool)
            lead[1:] = rows_a[1:] != rows_a[:-1]
            distance[rows_a[lead]] = dist[lead]
        return DetectionBatch(distance, ~inside, p, table, first)


def _simple_runs(d: np.ndarray, rows: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(K,) True where run k's excess is > 0 in every bin and has no interior local minimum
    (``e[j] <= e[j-1] and e[j] <= e[j+1]``): :func:`split_run` would return the whole run."""
    if not len(rows):
        return np.zeros(0, dtype=bool)
    lengths = ends - starts
    offsets = np.cumsum(lengths) - lengths
    cols = np.arange(int(lengths.sum())) - np.repeat(offsets - starts, lengths)
    ev = d[np.repeat(rows, lengths), cols]
    positive = np.minimum.reduceat(ev > 0, offsets)
    dip = np.zeros(len(ev), dtype=bool)
    dip[1:-1] = (ev[1:-1] <= ev[:-2]) & (ev[1:-1] <= ev[2:])
    dip[offsets] = False                                   # the ends of a run are not interior
    dip[offsets + lengths - 1] = False
    return positive.astype(bool) & ~np.maximum.reduceat(dip, offsets).astype(bool)
