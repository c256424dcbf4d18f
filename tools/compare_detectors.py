#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The paper's method and tofprox's detector (and its ablation) side by side on the same frames.

Renders with the simulator's public API (tofprox.sim), in this order: a reference sweep on a
regular grid over q4..q6 on power-up 1 under the reference lighting; the sensor power-cycled;
50 calibration frames at J_1 on power-up 2; then, on power-up 2, robot-only frames and frames
with one of the paper's objects at poses drawn uniformly inside the grid, plus robot-only frames
under halogen (model and calibration still from the reference lighting). Every detector sees the
same frames; per row: FPR (robot only), TPR and distance MAE (objects; MAE over the detected ones,
against the simulator's ground truth), FPR under halogen. Detectors run at their default
threshold (no matched-FPR search) and per frame (no temporal filter).

The numbers are only as good as the simulator they come from: they are not a claim about the
real sensor. Usage:
    .venv/bin/python tools/compare_detectors.py [--grid-step-deg 30] [--frames 600] [--seed 0]
        [--adaptive-budget 230] [--zones 9]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def render(scene, q, objects_rows, power, ambient, rng):
    """One noisy frame (N, 128) per row of q, with objects_rows[i] (or none) in view."""
    from tofprox.sim import sample_counts

    mean = np.zeros((len(q), 128))
    empty = [i for i, o in enumerate(objects_rows) if o is None]
    full = [i for i, o in enumerate(objects_rows) if o is not None]
    if empty:
        mean[empty] = scene.render_mean(q[empty], objects=(), power=power, ambient=ambient)[:, 0]
    if full:
        mean[full] = scene.render_mean_rows(q[full], [[objects_rows[i]] for i in full], power=power,
                                            ambient=ambient)[:, 0]
    return sample_counts(mean, rng, 1)[:, 0].astype(np.float64)


def adaptive_model(scene, power, args, rng):
    """``(coarse, adaptive)`` scattered models: the adaptive planner's coarse grid alone, and after
    its refinement rounds up to the budget (:func:`tofprox.sweep_adaptive.plan_rounds`, what
    ``tofprox sweep --adaptive`` visits), over the paper's 15° grid; each pose is rendered when
    the planner first asks for it (the test frames above stay inside the coarse grid's range,
    which is the 15° grid's)."""
    from tofprox.method._model import pose_statistics
    from tofprox.method._params import DetectionParams
    from tofprox.sim import REFERENCE_GRID, reference_grid, sample_counts
    from tofprox.sweep_adaptive import AdaptiveSettings, plan_rounds, variance_floor

    qall = reference_grid(grid=REFERENCE_GRID)
    params = DetectionParams()
    w0, (t0, t1) = params.window[0], params.detection_bins
    hists, stats, scales = {}, {}, []

    def stats_of(i):
        if i not in stats:
            mean = scene.render_mean(qall[i:i + 1], power=power, ambient=args.lighting)[:, 0]
            hists[i] = sample_counts(mean, rng, args.ref_frames)[0]
            m, v, scale = pose_statistics(hists[i], params)
            stats[i] = (m[t0 - w0:t1 - w0 + 1], v[t0 - w0:t1 - w0 + 1], len(hists[i]))
            scales.append(scale)
        return stats[i]

    coarse = plan_rounds(qall[:, REFERENCE_GRID["joints"]], tuple(REFERENCE_GRID["count"]),
                         AdaptiveSettings(budget=1), stats_of, 0.0)[0]
    for i in coarse:
        stats_of(i)
    floor = variance_floor(params, float(np.median(np.concatenate(scales))))  # the coarse round's
    rounds = plan_rounds(qall[:, REFERENCE_GRID["joints"]], tuple(REFERENCE_GRID["count"]),
                         AdaptiveSettings(budget=args.adaptive_budget), stats_of, floor)
    planned = [i for r in rounds for i in r]
    for i in planned:                   # the last round's poses: planned, not yet captured
        stats_of(i)
    return [_scattered(qall, {i: hists[i] for i in coarse}, "coarse grid only,"),
            _scattered(qall, {i: hists[i] for i in planned}, "adaptive,")]


def _scattered(qall, hists, label):
    from tofprox.method import ReferenceModel
    from tofprox.sim import REFERENCE_GRID

    idx = sorted(hists)
    return ReferenceModel.from_arrays(qall[idx], np.stack([hists[i] for i in idx]),
                                      joint_indices=tuple(REFERENCE_GRID["joints"]), grid=None,
                                      metadata={"adaptive": label})


def nine_zones(args) -> int:
    """Centre zone alone vs nine zones fused, both detectors, on the 3x3 map."""
    from tofprox.method import (DetectionParams, ReferenceModel, TofproxParams, ZoneFusion, calibrate,
                                make_detector)
    from tofprox.sim import (REFERENCE_GRID, PowerState, SimScene, SimWorld, random_grid_q,
                             random_placement, reference_grid, sample_counts)

    rng = np.random.default_rng(args.seed)
    k = int(round(args.grid_step_deg / 15.0))
    grid = dict(REFERENCE_GRID, step=[REFERENCE_GRID["step"][0] * k] * 3,
                count=[(c - 1) // k + 1 for c in REFERENCE_GRID["count"]])
    chans = tuple(range(1, 10))
    scene = SimScene(SimWorld(), zones="map1")
    power1, power2 = PowerState.draw(rng), PowerState.draw(rng)
    t0 = time.perf_counter()
    qref = reference_grid(grid=grid)
    mean = scene.render_mean(qref, chans, power=power1, ambient=args.lighting)      # (P, 9, 128)
    m1 = scene.render_mean(qref[:1], chans, power=power2, ambient=args.lighting)[0]
    models, cals = {}, {}
    for z in range(9):
        models[z] = ReferenceModel.from_arrays(qref, sample_counts(mean[:, z], rng, args.ref_frames),
                                               joint_indices=tuple(grid["joints"]), grid=grid)
        cals[z] = calibrate(models[z], sample_counts(m1[z:z + 1], rng, 50)[0], boot_counter=2)
    n = args.frames
    q_fp = random_grid_q(rng, n, grid=grid)
    h_fp = sample_counts(scene.render_mean(q_fp, chans, objects=(), power=power2,
                                           ambient=args.lighting), rng, 1)[:, 0].astype(float)
    q_tp = random_grid_q(rng, n, grid=grid)
    placed = [random_placement(rng) for _ in range(n)]
    h_tp = sample_counts(scene.render_mean_rows(q_tp, [[p[0]] for p in placed], chans, power=power2,
                                                ambient=args.lighting), rng, 1)[:, 0].astype(float)
    truth = np.array([p[1] for p in placed])
    print(f"rendered 9 zones (SPAD map 1): grid {grid['count']} ({len(qref)} poses x {args.ref_frames} "
          f"frames), {n} frames per test set, in {time.perf_counter() - t0:.0f} s (seed {args.seed})")
    print("tofprox.sim (default world and mount, not the eval's band), default thresholds, per frame - not a claim")
    print(f"{'detector':<40}{'FPR':>8}{'TPR':>8}{'MAE mm':>9}")
    base = DetectionParams()
    for name in ("paper", "tofprox"):
        # tofprox's zone z reads zone z's planar distance map; the paper's map is one for all.
        dets = {z: make_detector(name, models[z], TofproxParams(base=base, zone=z) if name == "tofprox" else base,
                                 cals[z]) for z in range(9)}
        centre = dets[4]
        for label, run in ((f"{name}, centre zone", lambda H, Q: centre.detect(H[:, 4], Q)),
                           (f"{name}, 9 zones fused", ZoneFusion(dets).detect)):
            fp = run(h_fp, q_fp).detected.mean()
            tp = run(h_tp, q_tp)
            hit = tp.detected
            mae = float(np.abs(tp.distance_m[hit] - truth[hit]).mean() * 1e3) if hit.any() else math.nan
            print(f"{label:<40}{fp:>8.3f}{hit.mean():>8.3f}{mae:>9.1f}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid-step-deg", type=float, default=30.0,
                    help="reference grid step (the paper: 15; 30 renders 8x faster)")
    ap.add_argument("--ref-frames", type=int, default=20, help="frames per reference pose")
    ap.add_argument("--frames", type=int, default=600, help="test frames per set")
    ap.add_argument("--lighting", default="dim_led", help="reference lighting preset")
    ap.add_argument("--adaptive-budget", type=int, default=0,
                    help="also build a model from an adaptive sweep of this many poses over the "
                         "15° grid (tofprox.sweep_adaptive's planner) and score both detectors on it")
    ap.add_argument("--matched-fpr", type=float, default=0.002,
                    help="also report TPR at the largest threshold with FPR <= this (0: skip)")
    ap.add_argument("--zones", type=int, choices=(1, 9), default=1,
                    help="9: instead, render the 3x3 map (SPAD map 1) and compare the centre zone "
                         "alone with all nine zones fused (ZoneFusion), per detector")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.zones == 9:
        return nine_zones(args)

    from tofprox.method import (DetectionParams, ReferenceModel, ablation_variants, calibrate,
                                make_detector)
    from tofprox.sim import (REFERENCE_GRID, PowerState, SimScene, SimWorld, random_grid_q,
                             random_placement, reference_grid, sample_counts)

    rng = np.random.default_rng(args.seed)
    k = args.grid_step_deg / 15.0
    if abs(k - round(k)) > 1e-9 or k < 1:
        raise SystemExit("error: --grid-step-deg must be a multiple of 15")
    k = int(round(k))
    step = REFERENCE_GRID["step"][0] * k
    count = [(c - 1) // k + 1 for c in REFERENCE_GRID["count"]]
    grid = dict(REFERENCE_GRID, step=[step] * 3, count=count)
    scene = SimScene(SimWorld())
    power1, power2 = PowerState.draw(rng), PowerState.draw(rng)
    t0 = time.perf_counter()
    qref = reference_grid(grid=grid)
    mean = scene.render_mean(qref, power=power1, ambient=args.lighting)[:, 0]
    model = ReferenceModel.from_arrays(qref, sample_counts(mean, rng, args.ref_frames),
                                       joint_indices=tuple(grid["joints"]), grid=grid)
    j1 = qref[:1]
    m1 = scene.render_mean(j1, power=power2, ambient=args.lighting)[:, 0]
    cal = calibrate(model, sample_counts(m1, rng, 50)[0], boot_counter=2)
    n = args.frames
    q_fp = random_grid_q(rng, n, grid=grid)
    h_fp = render(scene, q_fp, [None] * n, power2, args.lighting, rng)
    q_tp = random_grid_q(rng, n, grid=grid)
    placed = [random_placement(rng) for _ in range(n)]
    h_tp = render(scene, q_tp, [p[0] for p in placed], power2, args.lighting, rng)
    truth = np.array([p[1] for p in placed])
    q_hal = random_grid_q(rng, n, grid=grid)
    h_hal = render(scene, q_hal, [None] * n, power2, "halogen", rng)
    print(f"rendered: grid {count} at {args.grid_step_deg:g}° ({len(qref)} poses x {args.ref_frames} "
          f"frames, {args.lighting}), {n} frames per test set, in {time.perf_counter() - t0:.0f} s "
          f"(seed {args.seed})")

    base = DetectionParams()
    rows = [("paper", make_detector("paper", model, base, cal))]
    for name, params in ablation_variants(base).items():
        rows.append((f"tofprox: {name}", make_detector("tofprox", model, params, cal)))
    temporal_sets = temporal_frames(scene, power2, args, rng, grid)
    if args.adaptive_budget:
        t0 = time.perf_counter()
        calib_frames = sample_counts(m1, rng, 50)[0]
        for amodel in adaptive_model(scene, power1, args, rng):
            acal = calibrate(amodel, calib_frames, boot_counter=2)
            label = f"{amodel.metadata['adaptive']} {len(amodel.J)} poses"
            rows.append((f"paper, {label}", make_detector("paper", amodel, base, acal)))
            rows.append((f"tofprox: all, {label}", make_detector("tofprox", amodel, None, acal)))
        print(f"adaptive sweep planned and rendered in {time.perf_counter() - t0:.0f} s")
    print("tofprox.sim (default world and mount, not the eval's band), default thresholds, per frame - not a claim")
    print(f"{'detector':<40}{'FPR':>8}{'TPR':>8}{'MAE mm':>9}{'FPR halogen':>13}")
    for name, det in rows:
        fp = det.detect(h_fp, q_fp).detected.mean()
        tp = det.detect(h_tp, q_tp)
        hit = tp.detected
        mae = float(np.abs(tp.distance_m[hit] - truth[hit]).mean() * 1e3) if hit.any() else math.nan
        hal = det.detect(h_hal, q_hal).detected.mean()
        print(f"{name:<40}{fp:>8.3f}{hit.mean():>8.3f}{mae:>9.1f}{hal:>13.3f}")
    print_temporal(rows, temporal_sets)
    if args.matched_fpr:
        print_matched(model, cal, base, args.matched_fpr, (h_fp, q_fp), (h_tp, q_tp, truth))
    return 0


#: Thresholds t tried for the matched-FPR rows (the paper's 1e-3 down to 1e-40).
T_GRID = tuple(10.0 ** -k for k in (*range(3, 16), 20, 25, 30, 40))


def print_matched(model, cal, base, target, fp_set, tp_set):
    """Per detector, the largest t in T_GRID whose FPR on the robot-only set is <= target, and
    the TPR / MAE there (the threshold is chosen on the robot-only frames, scored on the object
    frames; with n robot-only frames an FPR below 1/n cannot be told from 0)."""
    from dataclasses import replace

    from tofprox.method import TofproxParams, make_detector

    (h_fp, q_fp), (h_tp, q_tp, truth) = fp_set, tp_set
    print(f"matched FPR <= {target} ({len(h_fp)} robot-only frames: one false positive = "
          f"{1 / len(h_fp):.4f}); t from {T_GRID[0]:g} down")
    print(f"{'detector':<40}{'t':>10}{'FPR':>8}{'TPR':>8}{'MAE mm':>9}")
    for name, make in (("paper", lambda b: make_detector("paper", model, b, cal)),
                       ("tofprox: all", lambda b: make_detector("tofprox", model, TofproxParams(base=b), cal))):
        for t in T_GRID:
            det = make(replace(base, t=t))
            fp = det.detect(h_fp, q_fp).detected.mean()
            if fp <= target:
                tp = det.detect(h_tp, q_tp)
                hit = tp.detected
                mae = float(np.abs(tp.distance_m[hit] - truth[hit]).mean() * 1e3) if hit.any() else math.nan
                print(f"{name:<40}{t:>10.0e}{fp:>8.3f}{hit.mean():>8.3f}{mae:>9.1f}")
                break
        else:
            print(f"{name:<40}{'none':>10}  (no t in the grid reaches FPR <= {target})")


#: Frames per still sequence of the temporal comparison.
SEQ_FRAMES = 8


def temporal_frames(scene, power, args, rng, grid):
    """Still sequences (the arm at rest, as in the paper's captures): SEQ_FRAMES noisy frames per
    pose, robot only and with an object; returns (q, robot-only, with object), each flattened."""
    from tofprox.sim import random_grid_q, random_placement, sample_counts

    n = max(1, args.frames // SEQ_FRAMES)
    q = random_grid_q(rng, n, grid=grid)
    fp = sample_counts(scene.render_mean(q, power=power, ambient=args.lighting)[:, 0], rng, SEQ_FRAMES)
    objs = [[random_placement(rng)[0]] for _ in range(n)]
    tp = sample_counts(scene.render_mean_rows(q, objs, power=power, ambient=args.lighting)[:, 0],
                       rng, SEQ_FRAMES)
    qq = np.repeat(q, SEQ_FRAMES, axis=0)
    return qq, fp.reshape(-1, 128).astype(float), tp.reshape(-1, 128).astype(float)


def print_temporal(rows, sets):
    """FPR/TPR of the k-of-n filter at 1, 3 and 5 frames of latency (decision at the last frame
    of each still sequence)."""
    from tofprox.method import LATENCY_PRESETS, k_of_n

    q, fp, tp = sets
    seq = np.repeat(np.arange(len(q) // SEQ_FRAMES), SEQ_FRAMES)
    last = np.flatnonzero(np.r_[seq[1:] != seq[:-1], True])
    print(f"temporal (k of n over still sequences of {SEQ_FRAMES} frames, {len(last)} per set; "
          "latency = frames until a decision when every frame detects)")
    print(f"{'detector':<40}" + "".join(f"{f'FPR/TPR @{lat} (k={k}/n={n})':>26}"
                                      for lat, (k, n) in LATENCY_PRESETS.items()))
    for name, det in rows:
        if not (name == "paper" or name.endswith(": all")):
            continue
        dfp, dtp = det.detect(fp, q).detected, det.detect(tp, q).detected
        cells = [f"{k_of_n(dfp, k, n, seq)[last].mean():.3f} / {k_of_n(dtp, k, n, seq)[last].mean():.3f}"
                 for k, n in LATENCY_PRESETS.values()]
        print(f"{name:<40}" + "".join(f"{c:>26}" for c in cells))


if __name__ == "__main__":
    raise SystemExit(main())
