# SPDX-License-Identifier: MIT
"""The distance step on the UW planar set (a fronto-parallel plane at 0.005-0.40 m, 159 frames).

No robot is in view, so the reference model is not involved: ambient removal -> trim -> peak ->
distance, with the paper's map, a sub-bin peak, and a map fitted on one half of the distances and
tested on the other (interleaved halves, so both span the whole range), and 5-fold cross-validated
per peak estimator (the fits of tofprox's planar maps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tofprox.method._distance_fit import cross_validate_bin_distance, fit_bin_distance, peak_positions
from tofprox.method._params import BinDistanceMap, DetectionParams
from tofprox.method._tofprox_params import CENTRE_ZONE

__all__ = ["planar_distance_report", "zone_map_report", "format_zone_map_report", "CENTRE_ZONE",
           "EVAL_RANGE_M", "PEAK_METHODS", "ZONE_PEAK_METHODS"]

#: Evaluation range of the headline figures (m): below 5 cm the plane's peak lies in or before
#: the trimmed-away bins and the centre zone has few counts (sensor-model.md §11).
EVAL_RANGE_M = (0.05, 0.40)
#: Peak estimators reported (``DetectionParams.subbin_peak`` values).
PEAK_METHODS = ("none", "parabolic", "gaussian", "spline")
#: Peak estimators of tofprox's per-zone maps (integer peak and ``subbin_position``).
ZONE_PEAK_METHODS = ("none", "gaussian")


def _mae_bias(pred: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    err = pred - truth
    return float(np.abs(err).mean()), float(err.mean())


def planar_distance_report(path: str | Path | None = None, params: DetectionParams | None = None,
                           eval_range_m: tuple[float, float] = EVAL_RANGE_M) -> dict:
    """Distance-step figures on the planar set.

    Parameters
    ----------
    path : the planar JSON (default: ``../shared/external/`` + ``PLANAR_SET``).
    params : window/trim/KDE settings (default: the paper's).
    eval_range_m : inclusive range of ground-truth distances scored, m.

    Returns
    -------
    dict with, per case ("centre", "centre_all", "pooled"), ``n`` and per peak method
    (:data:`PEAK_METHODS`) the paper-map ``mae_m``/``bias_m``; plus "held_out" (map fitted on
    even-indexed distances, scored on odd ones, per peak method) and "cv" (per peak method, the
    5-fold :class:`~tofprox.method.DistanceFitReport`) for the centre zone in the evaluation
    range. ``report["cv"]["none"]`` and ``report["cv"]["gaussian"]`` are the fits of
    :data:`~tofprox.method.PLANAR_MAP` and :data:`~tofprox.method.PLANAR_MAP_GAUSSIAN`.
    """
    from tofprox.datasets.uw_json import PLANAR_SET, load_uw_json, shared_external_dir

    params = params or DetectionParams()
    caps = load_uw_json(path or shared_external_dir() / PLANAR_SET)
    truth = caps.ground_truth_m
    paper = BinDistanceMap()
    lo, hi = eval_range_m
    in_range = (truth >= lo - 1e-9) & (truth <= hi + 1e-9)
    methods = PEAK_METHODS
    report: dict = {"eval_range_m": eval_range_m, "n_frames": len(caps)}

    centre = caps.zones[:, CENTRE_ZONE]
    peaks = {m: peak_positions(centre, params, subbin_peak=m) for m in methods}
    for name, sel in (("centre", in_range), ("centre_all", np.ones_like(in_range))):
        report[name] = {"n": int(sel.sum())}
        for m in methods:
            mae, bias = _mae_bias(paper.distance_m(peaks[m][sel]), truth[sel])
            report[name][m] = {"mae_m": mae, "bias_m": bias}

    # All 9 zones pooled (frames whose zone is flat - no counts - are skipped and counted).
    zones = caps.zones.reshape(-1, caps.zones.shape[-1])
    ztruth = np.repeat(truth, caps.zones.shape[1])
    w0, w1 = params.window
    usable = np.ptp(zones[:, w0:w1 + 1], axis=1) > 0
    zsel = usable & (ztruth >= lo - 1e-9) & (ztruth <= hi + 1e-9)
    report["pooled"] = {"n": int(zsel.sum()), "skipped_flat": int((~usable).sum())}
    for m in methods:
        pz = peak_positions(zones[zsel], params, subbin_peak=m)
        mae, bias = _mae_bias(paper.distance_m(pz), ztruth[zsel])
        report["pooled"][m] = {"mae_m": mae, "bias_m": bias}

    # Fitted map, held-out half: fit on even-indexed in-range frames, score on the odd ones.
    idx = np.flatnonzero(in_range)
    train, test = idx[0::2], idx[1::2]
    report["held_out"] = {"n_train": len(train), "n_test": len(test)}
    for m in methods:
        fitted = fit_bin_distance(peaks[m][train], truth[train])
        mae, bias = _mae_bias(fitted.distance_m(peaks[m][test]), truth[test])
        report["held_out"][m] = {"mae_m": mae, "bias_m": bias, "map": fitted.to_dict()}
    report["cv"] = {m: cross_validate_bin_distance(peaks[m][in_range], truth[in_range], k=5) for m in methods}
    return report


def format_planar_report(report: dict) -> str:
    """Human-readable lines of :func:`planar_distance_report`."""
    lo, hi = report["eval_range_m"]
    lines = [f"UW planar set: {report['n_frames']} frames; scored range {lo:.3f}-{hi:.3f} m "
             "(paper map 0.01387*bin - 0.1825 m unless noted)"]

    def row(label, entry):
        parts = [f"{m}: MAE {entry[m]['mae_m'] * 1e3:5.2f} mm (bias {entry[m]['bias_m'] * 1e3:+6.2f})"
                 for m in PEAK_METHODS]
        return f"  {label:<34} " + " | ".join(parts)

    lines.append(row(f"centre zone, n={report['centre']['n']}", report["centre"]))
    lines.append(row(f"centre zone, whole set n={report['centre_all']['n']}", report["centre_all"]))
    lines.append(row(f"9 zones pooled, n={report['pooled']['n']}", report["pooled"]))
    ho = report["held_out"]
    lines.append(row(f"fitted map, held-out half n={ho['n_test']}", ho))
    for m in PEAK_METHODS:
        mp = ho[m]["map"]
        lines.append(f"    fitted ({m}): {mp['slope_m_per_bin']:.6f} m/bin, {mp['intercept_m']:+.5f} m")
    for m in PEAK_METHODS:
        lines.append(f"  centre zone, peak {m}: {report['cv'][m]}")
    return "\n".join(lines)


def zone_map_report(path: str | Path | None = None, params: DetectionParams | None = None,
                    eval_range_m: tuple[float, float] = EVAL_RANGE_M) -> dict:
    """Each zone's own bin->metre map on the planar set, against the centre zone's map.

    Truth is the plane's distance (the sensor's distance to the plane's closest point). Per peak
    method (:data:`ZONE_PEAK_METHODS`) and zone z (0..8): ``n`` frames in range with counts;
    ``centre_map`` MAE/bias of the centre zone's fitted map (:data:`~tofprox.method.PLANAR_MAP` /
    ``PLANAR_MAP_GAUSSIAN``) read on zone z's peaks; ``cv`` the 5-fold
    :class:`~tofprox.method.DistanceFitReport` of zone z's own map (slope and intercept);
    ``held_out`` that map fitted on the even-indexed frames, scored on the odd ones;
    ``shared_slope_cv`` 5-fold CV of the centre map's slope with zone z's own intercept (does
    the zone need its own slope, or only its own zero?). ``report[m]["zones"][z]["cv"].mapping``
    are the fits of :data:`~tofprox.method.ZONE_PLANAR_MAPS` / ``ZONE_PLANAR_MAPS_GAUSSIAN``.
    """
    from tofprox.datasets.uw_json import PLANAR_SET, load_uw_json, shared_external_dir
    from tofprox.method._tofprox_params import PLANAR_MAP, PLANAR_MAP_GAUSSIAN

    params = params or DetectionParams()
    caps = load_uw_json(path or shared_external_dir() / PLANAR_SET)
    truth = caps.ground_truth_m
    lo, hi = eval_range_m
    w0, w1 = params.window
    report: dict = {"eval_range_m": eval_range_m, "n_frames": len(caps)}
    for m, centre_map in zip(ZONE_PEAK_METHODS, (PLANAR_MAP, PLANAR_MAP_GAUSSIAN)):
        zones = []
        for z in range(caps.zones.shape[1]):
            H = caps.zones[:, z]
            sel = (truth >= lo - 1e-9) & (truth <= hi + 1e-9) & (np.ptp(H[:, w0:w1 + 1], axis=1) > 0)
            pk, d = peak_positions(H[sel], params, subbin_peak=m), truth[sel]
            mae, bias = _mae_bias(centre_map.distance_m(pk), d)
            train, test = np.arange(len(d))[0::2], np.arange(len(d))[1::2]
            half = fit_bin_distance(pk[train], d[train])
            ho_mae, ho_bias = _mae_bias(half.distance_m(pk[test]), d[test])
            zones.append({"n": int(sel.sum()), "centre_map": {"mae_m": mae, "bias_m": bias},
                          "cv": cross_validate_bin_distance(pk, d, k=5),
                          "held_out": {"mae_m": ho_mae, "bias_m": ho_bias, "map": half.to_dict()},
                          "shared_slope_cv": cross_validate_bin_distance(
                              pk, d, k=5, slope_m_per_bin=centre_map.slope_m_per_bin)})
        report[m] = {"centre_map": centre_map.to_dict(), "zones": zones}
    return report


def format_zone_map_report(report: dict) -> str:
    """A Markdown table per peak method of :func:`zone_map_report` (mm)."""
    lo, hi = report["eval_range_m"]
    lines = [f"Per-zone maps on the UW planar set ({report['n_frames']} frames, scored {lo:.3f}-{hi:.3f} m)"]
    for m in ZONE_PEAK_METHODS:
        lines += ["", f"peak {m}:", "",
                  "| zone | n | zone map (m/bin, m) | 5-fold CV MAE / bias | even/odd MAE / bias "
                  "| centre map MAE / bias | centre slope + own intercept, CV MAE |",
                  "|---|---:|---|---:|---:|---:|---:|"]
        for z, e in enumerate(report[m]["zones"]):
            cv, ho, cm, ss = e["cv"], e["held_out"], e["centre_map"], e["shared_slope_cv"]
            lines.append(f"| {z} | {e['n']} | {cv.mapping.slope_m_per_bin:.6f} · bin {cv.mapping.intercept_m:+.5f} "
                         f"| {cv.mae_m * 1e3:.2f} / {cv.bias_m * 1e3:+.2f} | {ho['mae_m'] * 1e3:.2f} / "
                         f"{ho['bias_m'] * 1e3:+.2f} | {cm['mae_m'] * 1e3:.2f} / {cm['bias_m'] * 1e3:+.2f} "
                         f"| {ss.mae_m * 1e3:.2f} |")
    return "\n".join(lines)
