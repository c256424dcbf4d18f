# SPDX-License-Identifier: MIT
"""The paper's method and tofprox's detector on the same simulated frames (issue 13's proof).

Every detector row is scored at its own operating point, matched as the paper's is: the most
permissive (t, c) of the ``roc`` grid whose FPR on the robot-only captures is ≤ 0.002
(:func:`~tofprox.evaluate.experiments.matched_operating_point`). No object capture is looked at
to choose it; TPR and distance error on the object captures are predictions. Rows:

* ``rows``: per detector, TPR / FPR / distance MAE (cm, detected captures) and the FPR and TPR
  under halogen (the ambient setup's robot-only poses and the object captures, model and
  calibration swept under its reference light; same (t, c)).
* ``coarse``: on the robot-only and object captures inside the coarse grid (every
  ``coarse_subsample``-th grid value per joint), each detector on the full and the coarse grid,
  each at its own matched point on that grid.
* ``ablation``: tofprox's detector with each feature alone, none and all (c fixed to the
  configured one, t matched).
* ``temporal``: k-of-n over still sequences (``LATENCY_PRESETS``: 1, 3, 5 frames of latency),
  the decision at the last frame of each sequence, per detector at its per-frame matched point.
* ``targets``: issue 13's targets, when both detectors are scored.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tofprox.evaluate.adaptive import adaptive_rows, adaptive_target
from tofprox.evaluate.context import Captures, Context
from tofprox.evaluate.experiments import MATCHED_FPR, matched_operating_point
from tofprox.evaluate.metrics import mean_abs_error, rate

__all__ = ["side_by_side", "TARGETS"]

#: Issue 13's targets at matched FPR ≤ 0.002: TPR gain over the paper's method (points), distance
#: MAE ratio tofprox / paper, FPR under halogen.
TARGETS = {"tpr_gain_points": 10.0, "mae_ratio": 0.5, "halogen_fpr": 0.05}


def _subset(caps: Captures, keep: np.ndarray) -> Captures:
    return Captures(caps.scen.subset(keep), caps.counts[keep], caps.truth_m[keep], caps.onchip_m[keep])


def _score(ctx: Context, model: Any, pos: Captures, neg: Captures, c_values: list | None = None,
           **detect: Any) -> dict[str, Any]:
    """Matched point on ``neg`` (robot only), then TPR and distance MAE on ``pos`` there."""
    chosen, _ = matched_operating_point(ctx, model, neg, MATCHED_FPR, c_values=c_values, **detect)
    tc = {"t": chosen["t"], "c": chosen["c"]}
    hit = ctx.detect(pos, model, **tc, **detect)
    mae = mean_abs_error(hit["distance_m"], pos.truth_m)
    return {**tc, "reached": chosen["reached"],
            "fpr": rate(ctx.detect(neg, model, **tc, **detect)["detected"]),
            "tpr": rate(hit["detected"]),
            "mae_cm": {k: (v * 100 if k != "n" else v) for k, v in mae.items()}}


def _temporal(ctx: Context, methods: dict[str, dict]) -> dict[str, Any]:
    from tofprox.method import LATENCY_PRESETS, k_of_n

    sb = ctx.cfg["side_by_side"]
    n, f = sb["sequence_poses"], sb["sequence_frames"]
    sets = {"fpr": ctx.sequences("robot_only", n, f), "tpr": ctx.sequences("tpr", n, f)}
    out: dict[str, Any] = {"sequence_frames": f, "presets": {}}
    for lat, (k, nn) in LATENCY_PRESETS.items():
        if nn > f:
            continue
        out["presets"][str(lat)] = {"k": k, "n": nn}
    for name, row in methods.items():
        cells = {}
        for lat, kn in out["presets"].items():
            cell = {}
            for key, (caps, seq) in sets.items():
                det = ctx.detect(caps, ctx.model(), detector=name, t=row["t"], c=row["c"])["detected"]
                last = np.flatnonzero(np.r_[seq[1:] != seq[:-1], True])
                cell[key] = rate(k_of_n(det, kn["k"], kn["n"], seq)[last])
            cells[lat] = cell
        out[name] = cells
    return out


def side_by_side(ctx: Context) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The side-by-side table (module docstring)."""
    from tofprox.method import ablation_variants

    cfg = ctx.cfg
    methods = cfg.methods()
    pos, neg = ctx.captures("tpr"), ctx.captures("robot_only")
    halogen, halogen_pos = ctx.captures("ambient_halogen"), ctx.captures("ambient_tpr_halogen")
    amb_model = ctx.model(subsample=cfg["ambient"]["reference_subsample"], which="ambient")
    rows = {}
    for name in methods:
        row = _score(ctx, ctx.model(), pos, neg, detector=name)
        row["halogen_fpr"] = rate(ctx.detect(halogen, amb_model, which="ambient", detector=name,
                                             t=row["t"], c=row["c"])["detected"])
        # What the halogen FPR costs: the object captures under halogen (same model and point).
        row["halogen_tpr"] = rate(ctx.detect(halogen_pos, amb_model, which="ambient", detector=name,
                                             t=row["t"], c=row["c"])["detected"])
        rows[name] = row
    k = cfg["side_by_side"]["coarse_subsample"]
    coarse_model = ctx.model(k)
    inside = ~ctx.detect(neg, coarse_model)["out_of_range"]
    pos_in = ~ctx.detect(pos, coarse_model)["out_of_range"]
    cneg, cpos = _subset(neg, inside), _subset(pos, pos_in)
    step = [s * k for s in cfg["reference"]["step_deg"]]
    coarse = {"subsample": k, "step_deg": step, "full_step_deg": list(cfg["reference"]["step_deg"]),
              "n_robot_only": int(inside.sum()), "n_objects": int(pos_in.sum()), "rows": {}}
    for name in methods:
        for grid, model in (("full", ctx.model()), ("coarse", coarse_model)):
            coarse["rows"][f"{name}, {grid}"] = _score(ctx, model, cpos, cneg, detector=name)
    numbers: dict[str, Any] = {"matched_fpr_target": MATCHED_FPR, "methods": list(methods),
                               "rows": rows, "coarse": coarse, "n_robot_only": len(neg.scen),
                               "n_objects": len(pos.scen), "n_halogen": len(halogen.scen)}
    if "tofprox" in methods:
        c = [cfg["method"]["c"]]
        numbers["ablation"] = {label: _score(ctx, ctx.model(), pos, neg, c_values=c, detector="tofprox",
                                             variant=v)
                               for label, v in ablation_variants().items()}
    numbers["temporal"] = _temporal(ctx, rows)
    numbers["adaptive"] = adaptive_rows(ctx, numbers)      # 15° grid vs adaptive sweep (adaptive.py)
    if set(methods) == {"paper", "tofprox"}:
        numbers["targets"] = targets(numbers)
    arrays = {"tpr_fpr": np.array([[r["tpr"]["rate"], r["fpr"]["rate"]] for r in rows.values()])}
    return numbers, arrays


def targets(n: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Issue 13's targets from the side-by-side numbers: ``{name: {"value", "goal", "met"}}``."""
    p, t = n["rows"]["paper"], n["rows"]["tofprox"]
    gain = (t["tpr"]["rate"] - p["tpr"]["rate"]) * 100
    ratio = t["mae_cm"]["mae"] / p["mae_cm"]["mae"] if p["mae_cm"]["mae"] > 0 else float("nan")
    c = n["coarse"]["rows"]
    pf, tc = c["paper, full"], c["tofprox, coarse"]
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
