# SPDX-License-Identifier: MIT
"""tofprox's detector: the single-frame fast path and the batch against a plain reference.

The reference takes the detector's expected mean and variance (``expected()``, checked against
truth by construction in test_tofprox_interp.py) and does the rest as the method reads, one
frame and one bin at a time: p, flags, runs of >= c, the excess rule of :func:`split_run`, the
shadow-only fallback, the distance map, nearest first. Every feature is on, on frames with 0-2
objects, brighter ambient (the ambient features act) and out-of-range joint states.
"""

import itertools

import numpy as np
import pytest

from tofprox.method import Calibration, DetectionParams, TofproxDetector, TofproxParams
from tofprox.method._excess import split_run, subbin_position, z_threshold


def _frames(rng, grid, robot_mean, n):
    lo, hi = np.array(grid.start), np.array(grid.stop)
    q = np.zeros((n, 6))
    q[:, 3:] = lo + (hi - lo) * rng.random((n, 3))
    q[::11, 3 + rng.integers(0, 3)] += 2.0                     # out of range
    mean = robot_mean(q[:, 3:])
    bins = np.arange(128)
    for i in range(n):
        for _ in range(rng.integers(0, 3)):
            mean[i] += rng.uniform(2e2, 2e4) * np.exp(-0.5 * ((bins - rng.uniform(15, 80)) / 1.2) ** 2)
    mean[::3] += rng.uniform(0, 600, (len(mean[::3]), 1))     # brighter ambient than the sweep
    return rng.poisson(mean).astype(float), q


def _reference(det, h, q):
    """``(p, [(first, last, peak, distance_m), ...] nearest first)`` or None out of range."""
    base = det.params.base
    x, mu, var, inside = det.expected(h[None], q[None])
    if not inside[0]:
        return None
    x, mu, var = x[0], mu[0], var[0]
    p = np.exp(-(x - mu) ** 2 / (2.0 * var))
    z = z_threshold(base.t)
    t0 = base.detection_bins[0]
    parts, shadows, s = [], [], 0
    for flagged, group in itertools.groupby(p < base.t):      # runs of equal flags
        i = s + len(list(group))
        if not flagged or i - s < base.c:
            s = i
            continue
        e = list(x[s:i] - mu[s:i])
        found, positive = split_run(e, list(x[s:i]), list(np.sqrt(var[s:i])), z)
        (parts if positive else shadows).extend((s + a, s + b, s + pk) for a, b, pk in found)
        s = i
    to_m = det.params.bin_to_distance.distance_m
    # The sub-bin step reads the excess around a positive part's peak, h around a shadow's.
    src = x - mu if parts else x
    segs = [(a + t0, b + t0, pk + t0, float(to_m(subbin_position(src, pk) + t0)))
            for a, b, pk in (parts or shadows)]
    return p, sorted(segs, key=lambda seg: seg[3])


@pytest.mark.parametrize("calibrated", [False, True])
def test_single_frame_and_batch_follow_the_plain_reference(small_model, robot_mean, calibrated):
    rng = np.random.default_rng(40 + calibrated)
    params = DetectionParams(calibrate=calibrated)
    cal = Calibration(rng.normal(0, 3.0, 128), boot_counter=1) if calibrated else None
    det = TofproxDetector(small_model, TofproxParams(base=params), cal)
    H, q = _frames(rng, small_model.grid, robot_mean, 500)
    batch = det.detect(H, q)
    n_out = n_det = n_multi = 0
    for i in range(len(H)):
        want = _reference(det, H[i], q[i])
        one = det.detect(H[i], q[i])
        for got, rtol in ((batch[i], 1e-5), (one, 1e-2)):
            if want is None:
                assert got.out_of_range and got.distance_m is None and got.segments == ()
                continue
            p, segs = want
            # As exponents. The one-frame KDE search may land elsewhere on a flat top of the
            # density (same density to 1e-9, up to ~1e-3 count apart): a looser bound there.
            with np.errstate(divide="ignore"):                # p = 0: both exponents inf
                np.testing.assert_allclose(-np.log(got.p), -np.log(p), rtol=rtol, atol=1e-6)
            assert [s[:3] for s in got.segments] == [s[:3] for s in segs]
            np.testing.assert_allclose([s.distance_m for s in got.segments], [s[3] for s in segs],
                                       rtol=0, atol=1e-7)    # metres; sub-bin rounding only
        # Same segments; the sub-bin positions round differently in the two paths (< 1e-6 bin, m).
        assert [s[:3] for s in one.segments] == [s[:3] for s in batch[i].segments]
        np.testing.assert_allclose([s[3:] for s in one.segments], [s[3:] for s in batch[i].segments], atol=1e-6,
                                   rtol=0)
        n_out += want is None
        n_det += bool(one.segments)
        n_multi += len(one.segments) >= 2
    # The frames exercise what they are meant to: out of range, detections, split runs.
    assert n_out > 20 and n_det > 150 and n_multi > 10, (n_out, n_det, n_multi)
