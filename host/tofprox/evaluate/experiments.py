# SPDX-License-Identifier: MIT
"""The paper's eight experiments, each computed on the simulator through a :class:`Context`.

Each function returns ``(numbers, arrays)``: ``numbers`` is what the report prints (JSON-able),
``arrays`` holds the per-capture data the plots draw. Rates carry their counts (``k``, ``n``)
and a 95 % Wilson interval.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

import numpy as np

from tofprox.evaluate import bridge
from tofprox.evaluate.context import Captures, Context
from tofprox.evaluate.metrics import binned_rate, in_cm, mean_abs_error, rate

__all__ = ["EXPERIMENT_FUNCS"]

Result = tuple[dict[str, Any], dict[str, np.ndarray]]


def _condition_label(kind: str, prox_m: float) -> str:
    return f"{kind} @ {prox_m * 100:g} cm"


def self_detection(ctx: Context) -> Result:
    """§V-B: false-positive rate on robot-only poses vs sampling density, linear vs nearest.

    Sub-sampling by k keeps every k-th grid value, so the coarser grids end short of the full
    range; poses outside the coarsest grid are left out of every cell, so all cells are rated
    on the same poses.
    """
    cfg = ctx.cfg
    sd = cfg["self_detection"]
    caps = ctx.captures("robot_only")
    results = {}
    in_all = np.ones(len(caps.scen), dtype=bool)
    raw = {}
    for interp in sd["interpolations"]:
        for k in sd["subsample"]:
            det = ctx.detect(caps, ctx.model(k), interpolation=interp)
            raw[(interp, k)] = det
            in_all &= ~det["out_of_range"]
    arrays = {"in_range": in_all}
    rows = []
    for (interp, k), det in raw.items():
        r = rate(det["detected"][in_all])
        step = [s * k for s in cfg["reference"]["step_deg"]]
        n_poses = int(np.prod([len(range(0, c, k)) for c in cfg["reference"]["count"]]))
        rows.append({"interpolation": interp, "subsample": k, "step_deg": step,
                     "n_reference_poses": n_poses, "fpr": r})
        arrays[f"detected_{interp}_s{k}"] = det["detected"]
    results["rows"] = rows
    # The same detector at the reference nodes themselves (new noise, test power-up): what is
    # left there is noise and the power cycle; the rest of the FPR above is interpolation error.
    nodes = ctx.captures("grid_nodes")
    at_nodes = ctx.detect(nodes, ctx.model())
    results["fpr_at_nodes"] = rate(at_nodes["detected"])
    arrays["detected_at_nodes"] = at_nodes["detected"]
    # FPR of the full-density model by how far a pose lies from its nearest grid node (largest
    # per-joint distance, in grid steps: 0 = on a node, 0.5 = the middle of a cell).
    g = cfg.grid_rad()
    u = (caps.scen.q[:, g["joints"]] - np.asarray(g["start"])) / np.asarray(g["step"])
    off_node = np.abs(u - np.round(u)).max(axis=1)
    interp = cfg["method"]["interpolation"]
    if interp not in sd["interpolations"]:
        interp = sd["interpolations"][0]
    edges = np.linspace(0.0, 0.5, 6)
    results["fpr_by_node_distance"] = {
        "edges_steps": edges.tolist(), "interpolation": interp,
        "rates": binned_rate(off_node, raw[(interp, 1)]["detected"], edges)}
    arrays["off_node_steps"] = off_node
    results["n_test_poses"] = len(caps.scen)
    results["n_rated"] = int(in_all.sum())
    fpr = {(r["interpolation"], r["subsample"]): r["fpr"]["rate"] for r in rows}
    checks = {}
    if {"kuhn", "nearest"} <= set(sd["interpolations"]):
        checks["linear_at_most_nearest"] = all(
            fpr[("kuhn", k)] <= fpr[("nearest", k)] for k in sd["subsample"])
    for interp in sd["interpolations"]:
        seq = [fpr[(interp, k)] for k in sorted(sd["subsample"])]
        checks[f"{interp}_rises_with_coarser_grid"] = bool(seq[-1] >= seq[0])
    results["checks"] = checks
    return results, arrays


def true_positive(ctx: Context) -> Result:
    """§V-C: TPR overall, per object condition, and per object by distance from the sensor."""
    cfg = ctx.cfg
    tp = cfg["true_positive"]
    caps = ctx.captures("tpr")
    det = ctx.detect(caps, ctx.model())
    s = caps.scen
    hit = det["detected"]
    lo, hi = tp["distance_cm"]
    edges = np.arange(lo, hi + tp["distance_bin_cm"], tp["distance_bin_cm"])
    edges[-1] = max(edges[-1], hi)
    by_condition = {}
    for kind, prox in tp["conditions"]:
        mask = (s.kind == kind) & np.isclose(s.proximity_m, prox / 100)
        by_condition[_condition_label(kind, prox / 100)] = rate(hit[mask])
    by_object_distance = {}
    for kind in dict.fromkeys(c[0] for c in tp["conditions"]):
        mask = s.kind == kind
        by_object_distance[kind] = binned_rate(s.distance_m[mask] * 100, hit[mask], edges)
    numbers = {
        "tpr": rate(hit),
        "n_out_of_range": int(det["out_of_range"].sum()),
        "by_condition": by_condition,
        "by_object_distance": by_object_distance,
        "distance_edges_cm": edges.tolist(),
    }
    arrays = {"detected": hit, "distance_m": det["distance_m"], "truth_m": caps.truth_m,
              "requested_m": s.distance_m, "proximity_m": s.proximity_m,
              "kind": s.kind.astype(str)}
    return numbers, arrays


def distance(ctx: Context) -> Result:
    """§V-D/E: distance error of our detections and of the on-chip baseline (best of two)."""
    caps = ctx.captures("tpr")
    det = ctx.detect(caps, ctx.model())
    truth = caps.truth_m
    ours = det["distance_m"]
    onchip = caps.onchip_m
    err = np.abs(onchip - truth[:, None])
    err = np.where(np.isfinite(err), err, np.inf)
    pick = np.argmin(err, axis=1)
    best = onchip[np.arange(len(truth)), pick]
    best = np.where(np.isfinite(err.min(axis=1)), best, np.nan)
    blind = ctx.cfg["distance"]["baseline_blind_spot_cm"] / 100
    reported = np.isfinite(best)
    numbers = {
        "ours_cm": in_cm(mean_abs_error(ours, truth)),
        "baseline_cm": in_cm(mean_abs_error(best, truth)),
        "baseline_max_cm": float(np.nanmax(best) * 100) if reported.any() else math.nan,
        "baseline_share_within_blind_spot": rate(best[reported] <= blind),
        "n_truth_beyond_blind_spot": int((truth > blind).sum()),
        "ours_within_2cm": rate(np.abs(ours[np.isfinite(ours)] - truth[np.isfinite(ours)]) <= 0.02),
    }
    arrays = {"truth_m": truth, "ours_m": ours, "baseline_m": best, "onchip_m": onchip,
              "kind": caps.scen.kind.astype(str)}
    return numbers, arrays


def fov(ctx: Context) -> Result:
    """§V-F: detection rate over distance × proximity to the arm (heatmap per object, pooled)."""
    f = ctx.cfg["fov"]
    caps = ctx.captures("fov")
    det = ctx.detect(caps, ctx.model())
    s = caps.scen
    hit = det["detected"]
    dists = np.asarray(f["distances_cm"]) / 100
    proxs = np.asarray(f["proximities_cm"]) / 100
    heat = {}
    for kind in [*f["objects"], "all"]:
        grid = np.full((len(proxs), len(dists)), np.nan)
        for i, p in enumerate(proxs):
            for j, d in enumerate(dists):
                mask = np.isclose(s.proximity_m, p) & np.isclose(s.distance_m, d)
                if kind != "all":
                    mask &= s.kind == kind
                if mask.any():
                    grid[i, j] = hit[mask].mean()
        heat[kind] = grid
    by_proximity = {f"{p * 100:g}": rate(hit[np.isclose(s.proximity_m, p)]) for p in proxs}
    numbers = {"by_proximity_cm": by_proximity, "distances_cm": f["distances_cm"],
               "proximities_cm": f["proximities_cm"], "n": len(s)}
    arrays = {f"heat_{k}": v for k, v in heat.items()}
    arrays["detected"] = hit
    matched, matched_arrays = _fov_matched(ctx, caps, proxs)
    numbers["matched"] = matched
    arrays.update(matched_arrays)
    return numbers, arrays


def _fov_matched(ctx: Context, caps: Captures, proxs: np.ndarray) -> Result:
    """The FoV captures scored by every detector row (:mod:`.rows`: centre zone, and all nine
    zones fused when ``[scene].zones`` is 9) at its matched point (robot-only FPR ≤ 0.002, the
    side-by-side's): detection rate by proximity to the arm, and which zone detected."""
    from tofprox.evaluate.rows import matched_point, rows, runner

    neg = ctx.captures("robot_only")
    out: dict[str, Any] = {}
    rates = []
    for row in rows(ctx):
        chosen = matched_point(ctx, row, neg)
        det = runner(ctx, row)(caps, t=chosen["t"], c=chosen["c"])
        hit = det["detected"]
        cell = {"t": chosen["t"], "c": chosen["c"], "reached": chosen["reached"],
                "by_proximity_cm": {f"{p * 100:g}": rate(hit[np.isclose(caps.scen.proximity_m, p)])
                                    for p in proxs}}
        if "zone" in det:
            cell["detections_per_zone"] = [int((det["zone"] == z).sum()) for z in range(bridge.N_ZONES)]
        out[row.name] = cell
        rates.append([cell["by_proximity_cm"][f"{p * 100:g}"]["rate"] for p in proxs])
    # "order": the rows of matched_by_proximity (the result file sorts "rows" by name).
    return {"rows": out, "order": list(out)}, {"matched_by_proximity": np.array(rates)}


def nlos(ctx: Context) -> Result:
    """§V-G: FPR with an object outside the FoV vs the robot alone, over t.

    The NLOS objects are the FoV captures at ``nlos.proximities_cm``. They are rendered on the
    NLOS setup (``nlos.finish``, three-bounce on) and again with three-bounce off, which isolates
    the three-bounce paths; the main setup's own FoV captures at those proximities are rated too.
    """
    cfg = ctx.cfg
    nl = cfg["nlos"]
    model = ctx.model(which="nlos")
    alone = ctx.captures("robot_only" if ctx.nlos_is_main() else "nlos_robot_only")
    sets = {"nlos_object_three_bounce_on": ctx.captures("nlos_objects_on"),
            "nlos_object_three_bounce_off": ctx.captures("nlos_objects_off"),
            "robot_alone": alone}
    curves: dict[str, list] = {name: [] for name in sets}
    for t in nl["t_values"]:
        for name, caps in sets.items():
            curves[name].append(rate(ctx.detect(caps, model, which="nlos", t=t)["detected"]))
    at_default = {name: rate(ctx.detect(caps, model, which="nlos")["detected"])
                  for name, caps in sets.items()}
    fovc = ctx.captures("fov")
    keep = np.isin(np.round(fovc.scen.proximity_m * 100, 6), nl["proximities_cm"])
    main_fov = fovc.subset(keep)
    main = {"objects_outside_fov": rate(ctx.detect(main_fov, ctx.model())["detected"]),
            "robot_alone": rate(ctx.detect(ctx.captures("robot_only"), ctx.model())["detected"])}
    numbers = {"t_values": nl["t_values"], "curves": curves, "at_default_t": at_default,
               "finish": ctx.setups["nlos"].finish, "main_setup": main,
               "main_finish": ctx.setups["main"].finish,
               "checks": {"nlos_fpr_above_robot_alone": bool(
                   at_default["nlos_object_three_bounce_on"]["rate"]
                   > at_default["robot_alone"]["rate"])}}
    arrays = {f"fpr_{name}": np.array([r["rate"] for r in c]) for name, c in curves.items()}
    return numbers, arrays


def roc(ctx: Context) -> Result:
    """§V-H: operating points (FPR on robot-only poses, TPR on the object captures) over t and c."""
    cfg = ctx.cfg
    model = ctx.model()
    pos = ctx.captures("tpr")
    neg = ctx.captures("robot_only")
    m = cfg["method"]

    def point(**p: Any) -> dict:
        return {"tpr": rate(ctx.detect(pos, model, **p)["detected"]),
                "fpr": rate(ctx.detect(neg, model, **p)["detected"])}

    over_t = [{"t": t, "c": m["c"], **point(t=t)} for t in sorted(cfg["roc"]["t_values"])]
    over_c = [{"t": m["t"], "c": c, **point(c=c)} for c in sorted(cfg["roc"]["c_values"])]

    def monotone(rows: list, key: str, sign: int) -> bool:
        vals = [r[key]["rate"] for r in rows]
        return all(sign * (b - a) >= 0 for a, b in zip(vals, vals[1:]))

    checks = {"t_up_tpr_non_decreasing": monotone(over_t, "tpr", +1),
              "t_up_fpr_non_decreasing": monotone(over_t, "fpr", +1),
              "c_up_tpr_non_increasing": monotone(over_c, "tpr", -1),
              "c_up_fpr_non_increasing": monotone(over_c, "fpr", -1)}
    chosen, grid = matched_operating_point(ctx, model, neg, MATCHED_FPR)
    at_chosen = {"t": chosen["t"], "c": chosen["c"], **point(t=chosen["t"], c=chosen["c"])}
    at_default = {"t": m["t"], "c": m["c"], **point()}
    numbers = {"over_t": over_t, "over_c": over_c, "checks": checks, "matched_fpr_target": MATCHED_FPR,
               "matched": at_chosen, "default": at_default, "grid_points": len(grid),
               "object_mix": _object_mix(pos), "paper_point": {"tpr": 0.789, "fpr": 0.002}}
    arrays = {name: np.array([[r["fpr"]["rate"], r["tpr"]["rate"]] for r in rows])
              for name, rows in (("over_t", over_t), ("over_c", over_c))}
    return numbers, arrays


#: FPR the operating point is matched to: the paper's robot-only rate (§V-B, 0.002).
MATCHED_FPR = 0.002


def matched_operating_point(ctx: Context, model: Any, neg: Captures, target: float,
                            c_values: list | None = None, margins: Callable | None = None,
                            **detect: Any) -> tuple[dict, list]:
    """The paper's tuning of (t, c), on robot-only captures only: over the grid t × c of the
    ``roc`` section (or t × ``c_values``), the most permissive point (highest robot-only FPR,
    then lowest c, then highest t) whose FPR is ≤ ``target``. No object capture is looked at, so
    the TPR reported there is a prediction. Falls back to the point of lowest FPR if none
    reaches the target. ``detect``: passed to :meth:`Context.margins` (detector, variant);
    ``margins(caps, c_values)`` replaces that call (e.g. nine zones fused, :mod:`.rows`).
    One detection pass gives the decision at every grid point (:func:`bridge.run_margins`)."""
    cfg = ctx.cfg["roc"]
    cs = sorted(c_values or cfg["c_values"])
    margins = margins or (lambda caps, c: ctx.margins(caps, model, c, **detect))
    m = margins(neg, cs)
    grid = []
    for k, c in enumerate(cs):
        for t in sorted(cfg["t_values"]):
            grid.append({"t": t, "c": c, "fpr": float(np.mean(m[:, k] < t))})
    ok = [g for g in grid if g["fpr"] <= target]
    if ok:
        best = max(ok, key=lambda g: (g["fpr"], -g["c"], g["t"]))
    else:
        best = min(grid, key=lambda g: (g["fpr"], g["c"], -g["t"]))
    return dict(best, reached=bool(ok)), grid


def _object_mix(caps: Captures) -> dict[str, int]:
    """Captures per object kind (the mix every TPR row is rated on)."""
    kinds, counts = np.unique(np.asarray(caps.scen.kind).astype(str), return_counts=True)
    return {str(k): int(n) for k, n in zip(kinds, counts) if k}


def ablation(ctx: Context) -> Result:
    """§V-H table: TPR and FPR for base, no preprocessing, no calibration, no bin trimming."""
    pos = ctx.captures("tpr")
    neg = ctx.captures("robot_only")
    settings = {
        "base": ({}, True),
        "no_preprocessing": ({"preprocess": False}, False),
        "no_calibration": ({"calibrate": False}, True),
        "no_trimming": ({"trim": None}, True),
    }
    rows = {}
    for name in ctx.cfg["ablation"]["conditions"]:
        params, pre = settings[name]
        model = ctx.model(preprocess=pre)
        rows[name] = {"tpr": rate(ctx.detect(pos, model, **params)["detected"]),
                      "fpr": rate(ctx.detect(neg, model, **params)["detected"])}
    arrays = {"tpr_fpr": np.array([[r["tpr"]["rate"], r["fpr"]["rate"]] for r in rows.values()])}
    ref, test = ctx.setups["main"].power_ups
    power = {name: dataclasses.asdict(ctx.sim.power_state(k))
             for name, k in (("reference", ref), ("test", test))}
    return {"rows": rows, "power_states": power}, arrays


def ambient(ctx: Context) -> Result:
    """§V-I table: FPR under four light levels, with and without preprocessing.

    A new reference is swept under ``ambient.reference_lighting`` (the paper's dim LED), on its
    own pair of power-ups; calibration frames are taken under the reference lighting.
    """
    amb = ctx.cfg["ambient"]
    k = amb["reference_subsample"]
    rows = {}
    for lighting in amb["lightings"]:
        caps = ctx.captures(f"ambient_{lighting}")
        row = {}
        for name, pre in (("base", True), ("no_preprocessing", False)):
            model = ctx.model(subsample=k, preprocess=pre, which="ambient")
            det = ctx.detect(caps, model, which="ambient", preprocess=pre)
            row[name] = rate(det["detected"])
        # Median DC (counts/bin) over bins 1-9, before the crosstalk peak: the ambient level.
        row["dc_counts"] = float(np.median(caps.counts[:, 1:10]))
        rows[lighting] = row
    arrays = {"fpr": np.array([[r["base"]["rate"], r["no_preprocessing"]["rate"]]
                               for r in rows.values()])}
    return {"rows": rows, "reference_lighting": amb["reference_lighting"]}, arrays


def _side_by_side(ctx: Context) -> Result:
    from tofprox.evaluate.side_by_side import side_by_side

    return side_by_side(ctx)


EXPERIMENT_FUNCS: dict[str, Callable[[Context], Result]] = {
    "self_detection": self_detection,
    "true_positive": true_positive,
    "distance": distance,
    "fov": fov,
    "nlos": nlos,
    "roc": roc,
    "ablation": ablation,
    "ambient": ambient,
    "side_by_side": _side_by_side,
}
