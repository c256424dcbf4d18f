# SPDX-License-Identifier: MIT
"""The paper's method and tofprox's detector on the same simulated frames (issue 13's proof).

Every detector row (:mod:`tofprox.evaluate.rows`: "paper", "tofprox" on the centre zone and,
with ``[scene].zones`` = 9, "paper, 9 zones", "tofprox, 9 zones" fused over every zone) is
scored at its own operating point, matched as the paper's is: the most permissive (t, c) of the
``roc`` grid whose FPR on the robot-only captures is ≤ 0.002 (for a nine-zone row the FPR of
the fused decision; :func:`~tofprox.evaluate.rows.matched_point`). No object capture is looked
at to choose it; TPR and distance error on the object captures are predictions. Distance error
is against the truth distance, the sensor to the object's closest point. Rows:

* ``rows``: per detector row, TPR / FPR / distance MAE (cm, detected captures) and the FPR and
  TPR under halogen (the ambient setup's robot-only poses and the object captures, model(s) and
  calibration(s) swept under its reference light; same (t, c)). Nine-zone rows add which zone
  made the fused detections (``by_zone``).
* ``coarse``: on the robot-only and object captures inside the coarse grid (every
  ``coarse_subsample``-th grid value per joint), each row on the full and the coarse grid,
  each at its own matched point on that grid.
* ``ablation``: tofprox's detector with each feature alone, none and all (centre zone, c fixed
  to the configured one, t matched).
* ``temporal``: k-of-n over still sequences (``LATENCY_PRESETS``: 1, 3, 5 frames of latency),
  the decision at the last frame of each sequence, per row at its per-frame matched point.
* ``targets``: issue 13's targets for tofprox's full detector ("tofprox, 9 zones") and for
  tofprox on the centre zone, each against the paper's method, when both detectors are scored.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tofprox.evaluate.adaptive import adaptive_rows, adaptive_target
from tofprox.evaluate.context import Captures, Context
from tofprox.evaluate.experiments import MATCHED_FPR
from tofprox.evaluate.metrics import in_cm, mean_abs_error, rate
from tofprox.evaluate.rows import Row, matched_point, rows, runner

__all__ = ["side_by_side", "targets", "TARGETS"]

#: Issue 13's targets at matched FPR ≤ 0.002: TPR gain over the paper's method (points), distance
#: MAE ratio tofprox / paper, FPR under halogen.
TARGETS = {"tpr_gain_points": 10.0, "mae_ratio": 0.5, "halogen_fpr": 0.05}

#: The comparisons the targets are judged on: (label, tofprox row, paper row).
TARGET_PAIRS = (("tofprox, 9 zones vs paper", "tofprox, 9 zones", "paper"),
                ("tofprox (centre zone) vs paper", "tofprox", "paper"))


def _score(ctx: Context, row: Row, pos: Captures, neg: Captures, subsample: int = 1,
           key: str = "robot_only", c_values: list | None = None, variant: Any = None,
           variant_label: str = "") -> dict[str, Any]:
    """Matched point on ``neg`` (robot only), then TPR and distance MAE on ``pos`` there."""
    chosen = matched_point(ctx, row, neg, subsample, key, c_values, variant, variant_label)
    out, hit = score_at(chosen, runner(ctx, row, subsample, variant=variant), pos, neg)
    if "zone" in hit:
        out["by_zone"] = _by_zone(hit, pos.truth_m)
    return out


def score_at(chosen: dict[str, Any], run: Any, pos: Captures, neg: Captures) -> tuple[dict, dict]:
    """``(row, hits)`` at the matched point ``chosen``: its t, c and whether it reached the
    target, FPR on ``neg``, TPR and distance MAE (cm) on ``pos``; ``run(caps, t=, c=)`` detects."""
    tc = {"t": chosen["t"], "c": chosen["c"]}
    hit = run(pos, **tc)
    return ({**tc, "reached": chosen["reached"], "fpr": rate(run(neg, **tc)["detected"]),
             "tpr": rate(hit["detected"]), "mae_cm": in_cm(mean_abs_error(hit["distance_m"], pos.truth_m))},
            hit)


def _by_zone(hit: dict[str, np.ndarray], truth_m: np.ndarray) -> dict[str, Any]:
    """Which zone made the fused detections: captures per zone, the centre zone's own TPR (the
    one-zone row's decision on the same frames), and distance MAE by centre vs outer zone."""
    from tofprox.evaluate.bridge import CENTRE_ZONE, N_ZONES

    zone, per = hit["zone"], hit["per_zone_detected"]
    outer = hit["detected"] & (zone != CENTRE_ZONE)
    centre = hit["detected"] & (zone == CENTRE_ZONE)
    return {"detections_per_zone": [int((zone == z).sum()) for z in range(N_ZONES)],
            "centre_zone_tpr": rate(per[:, CENTRE_ZONE]),
            "only_outer_zones": rate(hit["detected"] & ~per[:, CENTRE_ZONE]),
            "mae_cm_centre": in_cm(mean_abs_error(np.where(centre, hit["distance_m"], np.nan), truth_m)),
            "mae_cm_outer": in_cm(mean_abs_error(np.where(outer, hit["distance_m"], np.nan), truth_m))}


def _temporal(ctx: Context, scored: dict[str, dict], specs: dict[str, Row]) -> dict[str, Any]:
    from tofprox.method import LATENCY_PRESETS, k_of_n

    sb = ctx.cfg["side_by_side"]
    n, f = sb["sequence_poses"], sb["sequence_frames"]
    sets = {"fpr": ctx.sequences("robot_only", n, f), "tpr": ctx.sequences("tpr", n, f)}
    out: dict[str, Any] = {"sequence_frames": f, "presets": {}}
    for lat, (k, nn) in LATENCY_PRESETS.items():
        if nn > f:
            continue
        out["presets"][str(lat)] = {"k": k, "n": nn}
    for name, row in scored.items():
        run = runner(ctx, specs[name])
        det = {key: run(caps, t=row["t"], c=row["c"])["detected"] for key, (caps, _) in sets.items()}
        cells = {}
        for lat, kn in out["presets"].items():
            cell = {}
            for key, (_, seq) in sets.items():
                last = np.flatnonzero(np.r_[seq[1:] != seq[:-1], True])
                cell[key] = rate(k_of_n(det[key], kn["k"], kn["n"], seq)[last])
            cells[lat] = cell
        out[name] = cells
    return out


def _coarse(ctx: Context, specs: dict[str, Row], pos: Captures, neg: Captures) -> dict[str, Any]:
    """Each row on the full and the coarse grid, on the captures inside the coarse grid."""
    cfg = ctx.cfg
    k = cfg["side_by_side"]["coarse_subsample"]
    coarse_model = ctx.model(k)
    inside = ~ctx.detect(neg, coarse_model)["out_of_range"]
    pos_in = ~ctx.detect(pos, coarse_model)["out_of_range"]
    cneg, cpos = neg.subset(inside), pos.subset(pos_in)
    step = [s * k for s in cfg["reference"]["step_deg"]]
    coarse = {"subsample": k, "step_deg": step, "full_step_deg": list(cfg["reference"]["step_deg"]),
              "n_robot_only": int(inside.sum()), "n_objects": int(pos_in.sum()), "rows": {}}
    for name, row in specs.items():
        for grid, sub in (("full", 1), ("coarse", k)):
            coarse["rows"][f"{name}, {grid}"] = _score(ctx, row, cpos, cneg, sub, key="robot_only_in_coarse")
    return coarse


def side_by_side(ctx: Context) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The side-by-side table (module docstring)."""
    from tofprox.method import ablation_variants

    cfg = ctx.cfg
    methods = cfg.methods()
    specs = {r.name: r for r in rows(ctx)}
    pos, neg = ctx.captures("tpr"), ctx.captures("robot_only")
    halogen, halogen_pos = ctx.captures("ambient_halogen"), ctx.captures("ambient_tpr_halogen")
    k_amb = cfg["ambient"]["reference_subsample"]
    scored = {}
    for name, spec in specs.items():
        row = _score(ctx, spec, pos, neg)
        amb = runner(ctx, spec, k_amb, "ambient")
        row["halogen_fpr"] = rate(amb(halogen, t=row["t"], c=row["c"])["detected"])
        # What the halogen FPR costs: the object captures under halogen (same model and point).
        row["halogen_tpr"] = rate(amb(halogen_pos, t=row["t"], c=row["c"])["detected"])
        scored[name] = row
    numbers: dict[str, Any] = {"matched_fpr_target": MATCHED_FPR, "methods": list(methods),
                               "rows": scored, "coarse": _coarse(ctx, specs, pos, neg),
                               "zones": int(cfg["scene"]["zones"]), "n_robot_only": len(neg.scen),
                               "n_objects": len(pos.scen), "n_halogen": len(halogen.scen)}
    if "tofprox" in methods:
        c = [cfg["method"]["c"]]
        numbers["ablation"] = {label: _score(ctx, Row("tofprox"), pos, neg, c_values=c, variant=v,
                                             variant_label=label)
                               for label, v in ablation_variants().items()}
    numbers["temporal"] = _temporal(ctx, scored, specs)
    numbers["adaptive"] = adaptive_rows(ctx, numbers)      # 15° grid vs adaptive sweep (adaptive.py)
    if set(methods) == {"paper", "tofprox"}:
        numbers["targets"] = {label: targets(numbers, mine, theirs)
                              for label, mine, theirs in TARGET_PAIRS if mine in scored}
    arrays = {"tpr_fpr": np.array([[r["tpr"]["rate"], r["fpr"]["rate"]] for r in scored.values()])}
    return numbers, arrays


def targets(n: dict[str, Any], mine: str = "tofprox", theirs: str = "paper") -> dict[str, dict[str, Any]]:
    """Issue 13's targets for row ``mine`` against row ``theirs`` from the side-by-side numbers:
    ``{name: {"value", "goal", "met"}}``."""
    p, t = n["rows"][theirs], n["rows"][mine]
    gain = (t["tpr"]["rate"] - p["tpr"]["rate"]) * 100
    ratio = t["mae_cm"]["mae"] / p["mae_cm"]["mae"] if p["mae_cm"]["mae"] > 0 else float("nan")
    c = n["coarse"]["rows"]
    pf, tc = c[f"{theirs}, full"], c[f"{mine}, coarse"]
    return {
        "both matched at FPR ≤ 0.002": {"value": float(p["reached"] and t["reached"]), "goal": "1",
                                        "met": bool(p["reached"] and t["reached"])},
        "TPR gain over the paper's method (points)": {
            "value": gain, "goal": f"≥ {TARGETS['tpr_gain_points']:g}", "met": bool(gain >= TARGETS["tpr_gain_points"])},
        "distance MAE, tofprox / paper": {
            "value": ratio, "goal": f"≤ {TARGETS['mae_ratio']:g}", "met": bool(ratio <= TARGETS["mae_ratio"])},
        "halogen FPR, tofprox": {
            "value": t["halogen_fpr"]["rate"], "goal": f"≤ {TARGETS['halogen_fpr']:g}",
            "met": bool(t["halogen_fpr"]["rate"] <= TARGETS["halogen_fpr"])},
        "coarse-grid tofprox TPR − full-grid paper TPR (points)": {
            "value": (tc["tpr"]["rate"] - pf["tpr"]["rate"]) * 100, "goal": "≥ 0 (both matched)",
            "met": bool(tc["reached"] and tc["tpr"]["rate"] >= pf["tpr"]["rate"])},
        **adaptive_target(n),
    }
