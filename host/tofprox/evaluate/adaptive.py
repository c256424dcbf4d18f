# SPDX-License-Identifier: MIT
"""Adaptive reference sampling in the side-by-side table: the paper's 15° grid against an
adaptive sweep of ``side_by_side.adaptive_budget`` poses (issue 13, goal: the full grid's
performance with ≤ 230 poses, a 1-hour sweep instead of 10).

The adaptive sweep is planned exactly as ``tofprox sweep --adaptive`` plans it on the robot
(:func:`tofprox.sweep_adaptive.plan_rounds`: the coarse grid, then rounds where the
variance-normalised leave-one-out error is highest). Its candidates are the full grid's nodes, so
every pose it visits was already rendered for the full sweep: the planner reads those poses'
statistics (the full model's rows) and the adaptive model is those rows, as a scattered model
(Delaunay interpolation) — what ``tofprox build-model`` makes of an adaptive sweep's store, with
the same frames. Nothing is rendered; the cost is the detectors' matched-point search.

Rows, each detector at its own matched point (FPR ≤ 0.002 on the robot-only captures, chosen on
them only; TPR on the object captures), on the same captures as the side-by-side ``rows``:
``"<detector>, 15° grid"`` (those rows) and ``"<detector>, adaptive N"``. The target: tofprox's
detector on the adaptive sweep at least as good as the paper's method on the full grid.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from tofprox.evaluate.context import Context

__all__ = ["adaptive_rows", "adaptive_target", "adaptive_model", "report_lines"]


def adaptive_model(ctx: "Context", budget: int) -> tuple[Any, list[list[int]]]:
    """``(model, rounds)``: the scattered model of an adaptive sweep of ``budget`` poses over the
    main setup's grid, and the planner's rounds (flat grid indices, C order)."""
    from tofprox.method import DetectionParams, ReferenceModel
    from tofprox.sweep_adaptive import AdaptiveSettings, plan_rounds, variance_floor

    full = ctx.model()
    params = DetectionParams()
    w0 = params.window[0]
    t0, t1 = params.detection_bins
    cols = slice(t0 - w0, t1 - w0 + 1)
    rounds = plan_rounds(full.J, tuple(full.grid.count), AdaptiveSettings(budget=budget),
                         lambda i: (full.M[i, cols], full.V[i, cols], int(full.n_frames[i])),
                         variance_floor(params, full.scale_counts))
    idx = np.array(sorted(i for r in rounds for i in r))    # node 0 (J_1) is in the coarse grid
    # The variance floor's count scale stays the full sweep's median L1 norm (the floor does not
    # bind on these data: V is far above it in every detection bin).
    model = ReferenceModel(J=full.J[idx], M=full.M[idx], V=full.V[idx],
                           joint_indices=full.joint_indices, bins=full.bins, m1_raw=full.m1_raw,
                           j1=full.j1, preprocessing=dict(full.preprocessing),
                           scale_counts=full.scale_counts, n_frames=full.n_frames[idx], grid=None,
                           metadata=dict(full.metadata, grid=None, adaptive_sweep=True,
                                         adaptive_rounds=[len(r) for r in rounds]))
    return model, rounds


def adaptive_rows(ctx: "Context", numbers: dict[str, Any]) -> dict[str, Any] | None:
    """The adaptive rows (module docstring); None when ``side_by_side.adaptive_budget`` is 0.

    ``numbers`` are the side-by-side numbers so far: their ``rows`` are the 15° rows."""
    budget = int(ctx.cfg["side_by_side"]["adaptive_budget"])
    if not budget:
        return None
    model, rounds = adaptive_model(ctx, budget)
    pos, neg = ctx.captures("tpr"), ctx.captures("robot_only")
    step = ctx.cfg["reference"]["step_deg"]
    full_label = f"{step[0]:g}° grid"
    n_full = int(np.prod(ctx.cfg["reference"]["count"]))
    out: dict[str, Any] = {"budget": budget, "n_poses": len(model.J), "n_full": n_full,
                           "full_label": full_label, "rounds": [len(r) for r in rounds], "rows": {}}
    for name in numbers["methods"]:
        out["rows"][f"{name}, {full_label}"] = dict(numbers["rows"][name], n_poses=n_full)
    for name in numbers["methods"]:
        row = _score_model(ctx, model, pos, neg, name)
        row["out_of_range"] = int(ctx.detect(pos, model, detector=name, interpolation="delaunay")
                                  ["out_of_range"].sum())
        out["rows"][f"{name}, adaptive {len(model.J)}"] = dict(row, n_poses=len(model.J))
    return out


def _score_model(ctx: "Context", model: Any, pos: Any, neg: Any, detector: str) -> dict[str, Any]:
    """Centre-zone ``detector`` on the scattered ``model`` (Delaunay): matched point on the
    robot-only captures ``neg``, then TPR and distance MAE (cm) on the object captures ``pos``."""
    from tofprox.evaluate.experiments import MATCHED_FPR, matched_operating_point
    from tofprox.evaluate.side_by_side import score_at

    kw = {"detector": detector, "interpolation": "delaunay"}
    chosen, _ = matched_operating_point(ctx, model, neg, MATCHED_FPR, **kw)
    return score_at(chosen, lambda caps, **tc: ctx.detect(caps, model, **kw, **tc), pos, neg)[0]


def adaptive_target(numbers: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"adaptive sweep tofprox TPR − 15° grid paper TPR (points)": {value, goal, met}}``, or
    nothing when the adaptive rows were not computed."""
    a = numbers.get("adaptive")
    if not a or not {"paper", "tofprox"} <= set(numbers["methods"]):
        return {}
    pf = a["rows"][f"paper, {a['full_label']}"]
    ta = a["rows"][f"tofprox, adaptive {a['n_poses']}"]
    gain = (ta["tpr"]["rate"] - pf["tpr"]["rate"]) * 100
    name = f"adaptive sweep ({a['n_poses']} poses) tofprox TPR − {a['full_label']} paper TPR (points)"
    return {name: {"value": gain, "goal": "≥ 0 (both matched)",
                   "met": bool(ta["reached"] and pf["reached"] and gain >= 0)}}


def report_lines(a: dict[str, Any] | None) -> list[str]:
    """The report's table of the adaptive rows (nothing when they were not computed)."""
    from tofprox.evaluate.report import _f, fmt_rate

    if not a:
        return []
    rounds = " + ".join(str(r) for r in a["rounds"])
    lines = ["", f"Full {a['full_label']} ({a['n_full']} poses) vs an adaptive sweep of {a['n_poses']} "
             f"of its poses (`tofprox sweep --adaptive --budget {a['budget']}`: rounds of {rounds}; "
             "scattered model, Delaunay), on all captures above, each at its own matched point:", "",
             "| detector, reference | poses | operating point | TPR | FPR | distance MAE (cm) |",
             "|---|---:|---|---|---|---|"]
    for name, r in a["rows"].items():
        op = f"t {r['t']:g}, c {r['c']}" + ("" if r["reached"] else " (FPR ≤ 0.002 not reached)")
        lines.append(f"| {name} | {r['n_poses']} | {op} | {fmt_rate(r['tpr'])} | "
                     f"{fmt_rate(r['fpr'], 4)} | {_f(r['mae_cm']['mae'])} (n {r['mae_cm']['n']}) |")
    return lines
