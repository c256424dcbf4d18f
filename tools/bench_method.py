#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Speed of tofprox.method against a naive, literal implementation, side by side in one run.

Paper-sized synthetic problem: a 12 x 16 x 12 grid (2,304 poses) over joints 4-6, window bins
1..80, detection bins 15..80 (66 bins), Poisson frames at random joint states inside the grid,
a quarter of them with an object.

* ours, single frame: ``Detector.detect(hist (128,), q (6,))``, one call per frame.
* ours, batched: ``Detector.detect(H (N, 128), Q (N, 6))``.
* ours without preprocessing (core: interpolation + likelihood + segments; no KDE).
* tofprox: tofprox's own detector (``TofproxDetector``, every feature on) on the same model and
  frames, single frame and batched (targets, issue 13: <= 50 µs single, >= 100,000 frames/s
  batched, printed beside the paper's method measured in the same run).
* naive: the text taken literally, per frame: KDE mode by a 0.5-count grid search over
  [min h - 3σ, median h + 3σ] (sensor-model.md §9), Delaunay.find_simplex + barycentric weights
  (scipy, "QJ"), then Python loops over bins for the likelihood, flags and segments.

Runs on one core (BLAS/OpenMP threads pinned to 1); every figure is the best of several passes,
the passes of the implementations interleaved (the machine may be shared). Usage:
    .venv/bin/python tools/bench_method.py [--frames 20000] [--passes 15] [--seed 0]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial import Delaunay  # noqa: E402

from tofprox.method import (DetectionParams, Detector, GridSpec, ReferenceModel,  # noqa: E402
                            TofproxDetector, TofproxParams)

BINS = np.arange(128)
GRID = GridSpec((3, 4, 5), (-math.pi, -5 * math.pi / 6, -math.pi / 2), (math.pi / 12,) * 3,
                (12, 16, 12))


def robot_mean(q: np.ndarray) -> np.ndarray:
    """Noise-free (N, 128) robot-only histogram for joint states q (N, 3)."""
    peak = 24 + 3 * np.sin(q[:, 0]) + 2 * np.cos(q[:, 1]) + q[:, 2]
    return (120.0 + 6e4 * np.exp(-0.5 * ((BINS[None] - peak[:, None]) / 1.2) ** 2)
            + 40 * np.exp(-0.5 * ((BINS[None] - 14) / 1.0) ** 2))


def build_model(rng: np.random.Generator, params: DetectionParams, n_frames: int = 20) -> ReferenceModel:
    J = GRID.nodes()
    hists = rng.poisson(robot_mean(J)[:, None, :], (len(J), n_frames, 128))
    return ReferenceModel.from_arrays(J, hists, params=params, grid=GRID)


def make_frames(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = np.array(GRID.start), np.array(GRID.stop)
    q3 = lo + (hi - lo) * rng.random((n, 3))
    mean = robot_mean(q3)
    obj = rng.random(n) < 0.25
    mean[obj] += 2e4 * np.exp(-0.5 * ((BINS[None] - rng.uniform(35, 70, obj.sum())[:, None]) / 1.2) ** 2)
    q = np.zeros((n, 6))
    q[:, 3:] = q3
    return rng.poisson(mean).astype(np.float64), q


class NaiveDetector:
    """The method as the text reads, one frame at a time (the baseline, not product code)."""

    def __init__(self, model: ReferenceModel, params: DetectionParams) -> None:
        self.model, self.params = model, params
        self.tri = Delaunay(model.J, qhull_options="QJ")
        w0 = params.window[0]
        self.t0, self.t1 = params.trim
        self.cols = slice(self.t0 - w0, self.t1 - w0 + 1)
        self.floor = params.variance_floor_counts2 / model.scale_counts ** 2

    def kde_offset(self, h: np.ndarray) -> float:
        s = self.params.kde_sigma
        xs = np.arange(h.min() - 3 * s, np.median(h) + 3 * s, 0.5)
        dens = np.exp(-((xs[:, None] - h[None, :]) ** 2) / (2 * s * s)).sum(axis=1)
        return float(xs[np.argmax(dens)])

    def detect(self, hist: np.ndarray, q: np.ndarray) -> float | None:
        p = self.params
        h = hist[p.window[0]:p.window[1] + 1]
        off = self.kde_offset(h)
        h = (h - off) / np.abs(h - off).sum()
        qs = q[list(self.model.joint_indices)]
        s = int(self.tri.find_simplex(qs))
        if s < 0:
            return None
        T = self.tri.transform[s]
        b = T[:3] @ (qs - T[3])
        bary = [b[0], b[1], b[2], 1.0 - b.sum()]
        verts = self.tri.simplices[s]
        h = h[self.cols]
        flags = []
        for i in range(len(h)):
            mu = sum(bary[k] * self.model.M[verts[k], self.cols.start + i] for k in range(4))
            var = max(sum(bary[k] * self.model.V[verts[k], self.cols.start + i] for k in range(4)), self.floor)
            flags.append(math.exp(-(h[i] - mu) ** 2 / (2 * var)) < p.t)
        best, run = None, 0
        for i in range(len(flags) + 1):
            if i < len(flags) and flags[i]:
                run += 1
                continue
            if run >= p.c:
                seg = h[i - run:i]
                peak = i - run + int(np.argmax(seg)) + self.t0
                d = p.bin_to_distance.distance_m(peak)
                best = d if best is None else min(best, d)
            run = 0
        return best


def interleaved_best(jobs: dict, passes: int) -> dict:
    """Best (minimum) over ``passes`` of the mean time per call of each job, in s.

    ``jobs`` maps a name to ``(fn, args_list)``. The passes of all jobs are interleaved, so every
    implementation (the naive baseline too) gets the same share of a shared machine's quiet
    moments; the minimum, not the median, estimates the code's own cost.
    """
    best = {name: math.inf for name in jobs}
    for _ in range(passes):
        for name, (fn, args_list) in jobs.items():
            t = time.perf_counter()
            for args in args_list:
                fn(*args)
            best[name] = min(best[name], (time.perf_counter() - t) / len(args_list))
    return best


def _same_segments(a, b) -> bool:
    """Same bins (first, last, peak) and positions within 1e-6 bin / distances within 1e-6 m."""
    return (len(a) == len(b) and all(x[:3] == y[:3] for x, y in zip(a, b))
            and all(np.allclose(x[3:], y[3:], rtol=0, atol=1e-6) for x, y in zip(a, b)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20000, help="frames in the batched run")
    ap.add_argument("--single", type=int, default=200, help="frames timed one by one per pass")
    ap.add_argument("--naive", type=int, default=50, help="frames per pass for the naive baseline")
    ap.add_argument("--agree", type=int, default=500, help="frames for the agreement check (untimed)")
    ap.add_argument("--passes", type=int, default=15, help="interleaved timing passes (best is kept)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    params = DetectionParams(calibrate=False)
    raw_params = DetectionParams(calibrate=False, preprocess=False)
    t = time.perf_counter()
    model = build_model(rng, params)
    raw_model = build_model(rng, raw_params)
    print(f"problem: grid {GRID.count} = {GRID.n_poses} poses, detection bins {params.trim} "
          f"({params.trim[1] - params.trim[0] + 1} bins); models built in {time.perf_counter() - t:.1f} s")
    det = Detector(model, params)
    raw_det = Detector(raw_model, raw_params)
    naive = NaiveDetector(model, params)
    t = time.perf_counter()
    tof = TofproxDetector(model, TofproxParams(base=params))
    print(f"tofprox detector built in {time.perf_counter() - t:.2f} s (displacement tables, leave-one-out)")
    H, Q = make_frames(rng, args.frames)

    # Agreement check on the frames the naive baseline runs.
    n_chk = args.agree
    ours = det.detect(H[:n_chk], Q[:n_chk]).distance_m
    theirs = np.array([np.nan if (d := naive.detect(H[i], Q[i])) is None else d for i in range(n_chk)])
    agree = float(np.mean((np.isnan(ours) & np.isnan(theirs)) | np.isclose(ours, theirs)))
    # tofprox's single-frame path against its batch (the same segments, frame by frame; the
    # sub-bin positions round differently in the two paths, so they agree to 1e-6 bin).
    tof_rows = tof.detect(H[:n_chk], Q[:n_chk]).segments
    tof_agree = float(np.mean([_same_segments(tof.detect(H[i], Q[i]).segments, tof_rows[i])
                               for i in range(n_chk)]))

    det.detect(H[:1000], Q[:1000])                                     # warm-up
    tof.detect(H[:1000], Q[:1000])
    singles = [(H[i], Q[i]) for i in range(args.single)]
    t_single = interleaved_best({"single": (det.detect, singles),
                                  "raw_single": (raw_det.detect, singles),
                                  "tof_single": (tof.detect, singles),
                                  "naive": (naive.detect, singles[:args.naive])}, args.passes)
    t_batch = interleaved_best({"batch": (det.detect, [(H, Q)]),
                                 "raw_batch": (raw_det.detect, [(H, Q)]),
                                 "tof_batch": (tof.detect, [(H, Q)])}, max(3, args.passes // 2))
    tof_single, tof_batch = t_single["tof_single"], t_batch["tof_batch"] / len(H)
    single, raw_single, naive_t = t_single["single"], t_single["raw_single"], t_single["naive"]
    batch, raw_batch = t_batch["batch"] / len(H), t_batch["raw_batch"] / len(H)

    print(f"{'implementation':<44}{'per frame':>14}{'frames/s':>14}")
    rows = [("ours, single frame (detect(hist, q))", single),
            (f"ours, batched (N={len(H)})", batch),
            ("ours, no preprocessing, single frame", raw_single),
            (f"ours, no preprocessing, batched (N={len(H)})", raw_batch),
            ("naive (find_simplex + Python loops), per frame", naive_t),
            ("tofprox detector, single frame", tof_single),
            (f"tofprox detector, batched (N={len(H)})", tof_batch)]
    for name, sec in rows:
        print(f"{name:<44}{sec * 1e6:>11.1f} µs{1 / sec:>14,.0f}")
    print(f"speed-up vs naive: single {naive_t / single:.1f}x, batched {naive_t / batch:.1f}x "
          f"(paper's method targets: single <= 50 µs, batched >= 100,000 frames/s, >= 20x naive)")
    print(f"agreement with naive on {n_chk} frames (same closest distance or both none): {agree:.1%} "
          "(differences: naive KDE is a 0.5-count grid, Delaunay vs Kuhn simplices)")
    print(f"tofprox single frame = its batch row on {n_chk} frames (same segments): {tof_agree:.1%}")
    print(f"paper's method targets met: single<=50us={single <= 50e-6} batched>=1e5/s={1 / batch >= 1e5} "
          f">=20x naive={naive_t / batch >= 20}")
    print(f"tofprox detector targets (single <= 50 µs, batched >= 100,000 frames/s, one core): "
          f"single {tof_single * 1e6:.1f} µs met={tof_single <= 50e-6}, "
          f"batched {1 / tof_batch:,.0f} frames/s met={1 / tof_batch >= 1e5}")
    print(f"  paper's method in the same run: single {single * 1e6:.1f} µs, batched {1 / batch:,.0f} frames/s; "
          f"tofprox / paper time: single {tof_single / single:.2f}x, batched {tof_batch / batch:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
