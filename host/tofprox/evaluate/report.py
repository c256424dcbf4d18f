# SPDX-License-Identifier: MIT
"""The markdown report: every number computed in this run, with the paper's beside it."""

from __future__ import annotations

import math
from typing import Any

from tofprox.evaluate.adaptive import report_lines as adaptive_report
from tofprox.evaluate.paper import PAPER

__all__ = ["render_report", "fmt_rate"]


def fmt_rate(r: dict | None, digits: int = 3) -> str:
    """``0.789 (217/275)`` from a rate dict; ``n/a`` when there is nothing to rate."""
    if not r or r["n"] == 0 or (isinstance(r["rate"], float) and math.isnan(r["rate"])):
        return "n/a"
    return f"{r['rate']:.{digits}f} ({r['k']}/{r['n']})"


def _f(x: Any, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.{digits}f}"


def _checks(checks: dict[str, bool]) -> list[str]:
    return [f"- {name.replace('_', ' ')}: **{'yes' if ok else 'NO'}**" for name, ok in checks.items()]


def _claims(name: str) -> list[str]:
    return [f"- paper: {c}" for c in PAPER[name].get("claims", [])]


def _self_detection(n: dict) -> list[str]:
    lines = [f"FPR on {n['n_rated']} of {n['n_test_poses']} random robot-only poses (those inside "
             "every sub-sampled grid).", "",
             "| interpolation | subsample | grid step (°) | reference poses | FPR (ours) |",
             "|---|---:|---|---:|---|"]
    for r in n["rows"]:
        step = "×".join(f"{s:g}" for s in r["step_deg"])
        lines.append(f"| {r['interpolation']} | {r['subsample']} | {step} | "
                     f"{r['n_reference_poses']} | {fmt_rate(r['fpr'], 4)} |")
    lines += ["", f"FPR at the {n['fpr_at_nodes']['n']} reference nodes themselves (fresh noise, "
              "after the power cycle): "
              f"{fmt_rate(n['fpr_at_nodes'], 4)}; the rest of the FPR above comes from "
              "interpolating between nodes."]
    nd = n.get("fpr_by_node_distance")
    if nd:
        e = nd["edges_steps"]
        lines += ["", f"FPR ({nd['interpolation']}, full grid, all test poses) by distance from the "
                  "nearest node (largest per-joint offset, grid steps):", "",
                  "| " + " | ".join(f"{a:.1f}–{b:.1f}" for a, b in zip(e, e[1:])) + " |",
                  "|" + "---|" * (len(e) - 1),
                  "| " + " | ".join(fmt_rate(r) for r in nd["rates"]) + " |"]
    return lines + [""] + _claims("self_detection") + _checks(n["checks"])


def _true_positive(n: dict) -> list[str]:
    p = PAPER["true_positive"]
    lines = ["| | ours | paper |", "|---|---|---|",
             f"| TPR (all captures) | {fmt_rate(n['tpr'])} | {p['tpr']:.3f} ({p['n_captures']} "
             "captures) |", "", "| object @ proximity | TPR (ours) |", "|---|---|"]
    lines += [f"| {k} | {fmt_rate(v)} |" for k, v in n["by_condition"].items()]
    edges = n["distance_edges_cm"]
    heads = [f"{a:g}–{b:g}" for a, b in zip(edges, edges[1:])]
    lines += ["", "TPR by distance from the sensor (cm):", "",
              "| object | " + " | ".join(heads) + " |", "|---|" + "---:|" * len(heads)]
    for kind, rates in n["by_object_distance"].items():
        lines.append(f"| {kind} | " + " | ".join(
            "n/a" if r["n"] == 0 else f"{r['rate']:.2f}" for r in rates) + " |")
    return lines + [""] + _claims("true_positive")


def _distance(n: dict) -> list[str]:
    p = PAPER["distance"]
    o, b = n["ours_cm"], n["baseline_cm"]
    return ["| | ours | paper |", "|---|---|---|",
            f"| MAE, our method (cm, over {o['n']} detections) | {_f(o['mae'])} | {p['mae_cm']} |",
            f"| median abs. error, our method (cm) | {_f(o['median'])} | – |",
            f"| bias, our method (cm) | {_f(o['bias'])} | – |",
            f"| detections within 2 cm of the truth | {fmt_rate(n.get('ours_within_2cm'))} | – |",
            f"| MAE, on-chip best of two (cm, {b['n']} captures) | {_f(b['mae'])} | – |",
            f"| largest on-chip estimate (cm) | {_f(n['baseline_max_cm'])} | "
            f"≈{p['baseline_max_cm']:g} (never beyond) |",
            f"| on-chip estimates within the blind-spot limit | "
            f"{fmt_rate(n['baseline_share_within_blind_spot'])} | all |",
            ""] + _claims("distance")


def _fov(n: dict) -> list[str]:
    lines = ["Detection rate by proximity to the arm (pooled over objects and distances; heatmap "
             "in fov.png):", "", "| proximity (cm) | detection rate |", "|---:|---|"]
    lines += [f"| {k} | {fmt_rate(v)} |" for k, v in n["by_proximity_cm"].items()]
    lines += [""] + _claims("fov")
    m = n.get("matched", {}).get("rows", {})
    if m:
        names = list(m)
        lines += ["", "The same captures scored by every detector row at its matched point (robot-only "
                  "FPR ≤ 0.002; for a nine-zone row the fused decision's FPR): one zone of nine vs all "
                  "nine fused (each zone its own model and calibration from the same sweep, the same "
                  "(t, c), the closest detection wins). Detection rate by proximity (right panel of "
                  "fov.png):", "",
                  "| proximity (cm) | " + " | ".join(f"{k} ({_tc(m[k])})" for k in names) + " |",
                  "|---:|" + "---|" * len(names)]
        for p in n["by_proximity_cm"]:
            lines.append(f"| {p} | " + " | ".join(fmt_rate(m[k]["by_proximity_cm"][p]) for k in names) + " |")
        zoned = [k for k in names if "detections_per_zone" in m[k]]
        if zoned:
            lines += ["", "Fused detections per zone (zone 0..8, 4 = centre): " + "; ".join(
                f"{k}: {m[k]['detections_per_zone']}" for k in zoned) + "."]
    return lines


def _nlos(n: dict) -> list[str]:
    lines = [f"Arm finish **{n['finish']}**, objects at the FoV captures' proximities outside "
             "the field of view.", "", "| condition | FPR at the default t |", "|---|---|"]
    lines += [f"| {k.replace('_', ' ')} | {fmt_rate(v)} |" for k, v in n["at_default_t"].items()]
    m = n["main_setup"]
    lines += [f"| main setup ({n['main_finish']}): objects outside FoV | "
              f"{fmt_rate(m['objects_outside_fov'])} |",
              f"| main setup ({n['main_finish']}): robot alone | {fmt_rate(m['robot_alone'])} |"]
    return lines + [""] + _claims("nlos") + _checks(n["checks"])


def _roc(n: dict) -> list[str]:
    lines = []
    if "matched" in n:
        mix = ", ".join(f"{k} {v}" for k, v in n["object_mix"].items())
        lines += [f"Operating point chosen on robot-only captures only (most permissive (t, c) of the "
                  f"{n['grid_points']}-point grid with FPR ≤ {n['matched_fpr_target']}); the TPR there is a "
                  f"prediction. Object mix: {mix}.", "",
                  "| operating point | t | c | TPR | FPR |", "|---|---:|---:|---|---|",
                  f"| matched FPR | {n['matched']['t']:g} | {n['matched']['c']} | {fmt_rate(n['matched']['tpr'])} "
                  f"| {fmt_rate(n['matched']['fpr'])} |",
                  f"| paper's defaults | {n['default']['t']:g} | {n['default']['c']} | "
                  f"{fmt_rate(n['default']['tpr'])} | {fmt_rate(n['default']['fpr'])} |",
                  f"| paper (its data) | 0.001 | 4 | {n['paper_point']['tpr']:.3f} | {n['paper_point']['fpr']:.3f} |",
                  ""]
    lines += ["| t | c | TPR | FPR |", "|---:|---:|---|---|"]
    for r in n["over_t"] + n["over_c"]:
        lines.append(f"| {r['t']:g} | {r['c']} | {fmt_rate(r['tpr'])} | {fmt_rate(r['fpr'])} |")
    return lines + [""] + _claims("roc") + _checks(n["checks"])


def _ablation(n: dict) -> list[str]:
    p = PAPER["ablation"]
    lines = ["| condition | TPR (ours) | TPR (paper) | FPR (ours) | FPR (paper) |",
             "|---|---|---:|---|---:|"]
    for name, r in n["rows"].items():
        lines.append(f"| {name.replace('_', ' ')} | {fmt_rate(r['tpr'])} | {p[name]['tpr']:.3f} | "
                     f"{fmt_rate(r['fpr'])} | {p[name]['fpr']:.3f} |")
    ps = n.get("power_states", {})
    if ps:
        lines += ["", "Simulated sensor state (reference sweep vs test power-up): " + "; ".join(
            f"{k}: gain {v['gain']:.4f}, time shift {v['shift']:+.4f} bin, crosstalk "
            f"×{v['crosstalk_scale']:.3f}" for k, v in ps.items()) + "."]
    return lines


def _ambient(n: dict) -> list[str]:
    p = PAPER["ambient"]
    lines = [f"Reference swept under {n['reference_lighting']}; FPR on robot-only poses.", "",
             "| lighting | paper lux | DC (counts/bin, ours) | FPR base (ours) | base (paper) | "
             "no preproc. (ours) | no preproc. (paper) |", "|---|---:|---:|---|---:|---|---:|"]
    for light, r in n["rows"].items():
        lines.append(f"| {light} | {p['lux'][light]} | {_f(r.get('dc_counts'), 0)} | "
                     f"{fmt_rate(r['base'], 4)} | "
                     f"{p['base'][light]:.4f} | {fmt_rate(r['no_preprocessing'], 4)} | "
                     f"{p['no_preprocessing'][light]:.4f} |")
    return lines


def _summary(results: dict[str, dict]) -> list[str]:
    """The headline numbers of the paper beside ours (rows only for experiments that ran)."""
    rows = []
    if "true_positive" in results:
        rows.append(("TPR, all object captures", fmt_rate(results["true_positive"]["tpr"]),
                     f"{PAPER['true_positive']['tpr']:.3f}"))
    if "roc" in results and "matched" in results["roc"]:
        mt = results["roc"]["matched"]
        rows.append((f"TPR / FPR at matched FPR ≤ {results['roc']['matched_fpr_target']} (t {mt['t']:g}, c {mt['c']})",
                     f"{fmt_rate(mt['tpr'])} / {fmt_rate(mt['fpr'])}", "0.789 / 0.002"))
    if "distance" in results:
        rows.append(("distance MAE (cm)", _f(results["distance"]["ours_cm"]["mae"]),
                     f"{PAPER['distance']['mae_cm']}"))
        rows.append(("largest on-chip best-of-two estimate (cm)",
                     _f(results["distance"]["baseline_max_cm"]),
                     f"≈{PAPER['distance']['baseline_max_cm']:g}"))
    if "ablation" in results:
        for name, r in results["ablation"]["rows"].items():
            p = PAPER["ablation"][name]
            rows.append((f"{name.replace('_', ' ')}: TPR / FPR",
                         f"{fmt_rate(r['tpr'])} / {fmt_rate(r['fpr'])}",
                         f"{p['tpr']:.3f} / {p['fpr']:.3f}"))
    if "ambient" in results:
        for light, r in results["ambient"]["rows"].items():
            rows.append((f"ambient {light}: FPR base / no preprocessing",
                         f"{fmt_rate(r['base'], 4)} / {fmt_rate(r['no_preprocessing'], 4)}",
                         f"{PAPER['ambient']['base'][light]:.4f} / "
                         f"{PAPER['ambient']['no_preprocessing'][light]:.4f}"))
    if not rows:
        return []
    return (["## Summary", "", "| quantity | ours | paper |", "|---|---|---|"]
            + [f"| {a} | {b} | {c} |" for a, b, c in rows])


def _mae(r: dict) -> str:
    m = r["mae_cm"]
    return f"{_f(m['mae'])} (n {m['n']})"


def _tc(r: dict) -> str:
    return f"t {r['t']:g}, c {r['c']}" + ("" if r["reached"] else ", not matched")


def _op(r: dict) -> str:
    return f"t {r['t']:g}, c {r['c']}" + ("" if r["reached"] else " (FPR ≤ 0.002 not reached)")


def _side_by_side(n: dict) -> list[str]:
    lines = [f"Same frames for every row; each detector at its own operating point, the most "
             f"permissive (t, c) with FPR ≤ {n['matched_fpr_target']} on the {n['n_robot_only']} "
             f"robot-only captures (chosen on those only). TPR and distance MAE on the "
             f"{n['n_objects']} object captures; halogen FPR on {n['n_halogen']} poses and halogen "
             "TPR on the object captures (ambient setup, same t and c).", "",
             "| detector | operating point | TPR | FPR | distance MAE (cm) | halogen FPR | halogen TPR |",
             "|---|---|---|---|---|---|---|"]
    for name, r in n["rows"].items():
        lines.append(f"| {name} | {_op(r)} | {fmt_rate(r['tpr'])} | {fmt_rate(r['fpr'], 4)} | "
                     f"{_mae(r)} | {fmt_rate(r['halogen_fpr'])} | {fmt_rate(r.get('halogen_tpr'))} |")
    lines += _zones_note(n)
    c = n["coarse"]
    step = "×".join(f"{s:g}" for s in c["step_deg"])
    full = "×".join(f"{s:g}" for s in c["full_step_deg"])
    lines += ["", f"Reference grid {full}° (full) vs {step}° (coarse), on the {c['n_robot_only']} "
              f"robot-only and {c['n_objects']} object captures inside the coarse grid:", "",
              "| detector, grid | operating point | TPR | FPR | distance MAE (cm) |", "|---|---|---|---|---|"]
    for name, r in c["rows"].items():
        lines.append(f"| {name} | {_op(r)} | {fmt_rate(r['tpr'])} | {fmt_rate(r['fpr'], 4)} | {_mae(r)} |")
    lines += adaptive_report(n.get("adaptive"))                      # tofprox.evaluate.adaptive
    if "ablation" in n:
        lines += ["", "Ablation of tofprox's detector (c fixed, t matched on robot-only captures):", "",
                  "| features | t | TPR | FPR | distance MAE (cm) |", "|---|---|---|---|---|"]
        for name, r in n["ablation"].items():
            lines.append(f"| {name} | {r['t']:g}{'' if r['reached'] else ' (not reached)'} | "
                         f"{fmt_rate(r['tpr'])} | {fmt_rate(r['fpr'], 4)} | {_mae(r)} |")
    tm = n["temporal"]
    if tm["presets"]:
        lines += ["", f"Temporal filter (k of n over still sequences of {tm['sequence_frames']} frames, "
                  "decision at the last frame; latency = frames to a decision when every frame "
                  "detects), FPR / TPR:", "",
                  "| detector | " + " | ".join(f"{lat} frame(s): k={p['k']}/n={p['n']}"
                                              for lat, p in tm["presets"].items()) + " |",
                  "|---|" + "---|" * len(tm["presets"])]
        for name in n["rows"]:
            lines.append(f"| {name} | " + " | ".join(
                f"{fmt_rate(tm[name][lat]['fpr'])} / {fmt_rate(tm[name][lat]['tpr'])}"
                for lat in tm["presets"]) + " |")
    if "targets" in n:
        pairs = list(n["targets"])
        lines += ["", "Issue 13's targets at matched FPR ≤ 0.002, for tofprox's full detector (all nine "
                  "zones fused) and for tofprox on the centre zone alone, each against the paper's "
                  "method (centre zone, exact):", "",
                  "| target | " + " | ".join(f"{p}: value | met" for p in pairs) + " | goal |",
                  "|---|" + "---:|---|" * len(pairs) + "---|"]
        for name in n["targets"][pairs[0]]:
            cells = [n["targets"][p][name] for p in pairs]
            lines.append(f"| {name} | " + " | ".join(
                f"{_f(t['value'])} | **{'yes' if t['met'] else 'NO'}**" for t in cells)
                + f" | {cells[0]['goal']} |")
    return lines


def _zones_note(n: dict) -> list[str]:
    """Where the nine-zone rows' numbers come from, and which zone detected."""
    zoned = {k: r for k, r in n["rows"].items() if "by_zone" in r}
    if not zoned:
        return []
    lines = ["", "Nine-zone rows: every zone of the same frames (the centre zone is the one-zone rows' "
             "frame; the other eight are SPAD map 1's zones around it), one reference model and one "
             "calibration per zone from the same sweep and calibration frames (same power-up "
             "protocol), one (t, c) for all zones matched on the fused FPR of the robot-only "
             "captures; the fused distance is the closest zone's, scored against the distance from "
             "the sensor to the object's closest point.", "",
             "| row | centre zone's own TPR | detected only by outer zones | detections per zone (0..8) "
             "| MAE, centre-zone detections (cm) | MAE, outer-zone detections (cm) |",
             "|---|---|---|---|---|---|"]
    for name, r in zoned.items():
        z = r["by_zone"]
        lines.append(f"| {name} | {fmt_rate(z['centre_zone_tpr'])} | {fmt_rate(z['only_outer_zones'])} | "
                     f"{z['detections_per_zone']} | {_mae({'mae_cm': z['mae_cm_centre']})} | "
                     f"{_mae({'mae_cm': z['mae_cm_outer']})} |")
    return lines


SECTIONS = {
    "self_detection": ("1. Self-detection rate vs reference sampling density", _self_detection,
                       "self_detection.png"),
    "true_positive": ("2. True positive rate by object and distance", _true_positive,
                      "true_positive.png"),
    "distance": ("3. Distance accuracy and the on-chip baseline", _distance, "distance.png"),
    "fov": ("4. Field of view", _fov, "fov.png"),
    "nlos": ("5. Non-line-of-sight objects", _nlos, "nlos.png"),
    "roc": ("6. Operating points over t and c", _roc, "roc.png"),
    "ablation": ("7. Ablation", _ablation, None),
    "ambient": ("8. Ambient light", _ambient, None),
    "side_by_side": ("9. Side by side: the paper's method and tofprox's detector", _side_by_side, None),
}


def render_report(results: dict[str, dict], meta: dict[str, Any]) -> str:
    """The report as markdown.

    Parameters
    ----------
    results:
        Experiment name -> the numbers it returned (missing experiments are listed as not run).
    meta:
        ``preset``, ``config`` (path), ``seed``, ``digest``, ``runtime_s`` (this invocation),
        ``experiment_runtime_s`` (per experiment, when computed), ``resumed`` (names loaded
        from an earlier run).
    """
    lines = [
        "# tofprox evaluation",
        "",
        "Every number below is computed on the simulator (tofprox.sim) with the method "
        "(tofprox.method) in this run; the paper's numbers (Sifferman, Gupta, Gleicher, RA-L 2025) "
        "stand beside them for comparison.",
        "",
        f"- preset: **{meta['preset']}**, config: `{meta['config']}`, seed {meta['seed']}, "
        f"config digest `{meta['digest']}`, code fingerprint `{meta.get('code', '')}` "
        "(tofprox.sim, tofprox.method, tofprox.evaluate)",
        f"- runtime of this invocation: **{meta['runtime_s']:.1f} s**"
        + (f" (resumed; loaded from an earlier run: {', '.join(meta['resumed'])})"
           if meta.get("resumed") else ""),
    ]
    times = meta.get("experiment_runtime_s") or {}
    if times:
        lines.append("- per experiment (s, incl. rendering it triggered): " + ", ".join(
            f"{k} {v:.1f}" for k, v in times.items()))
    lines += [""] + _summary(results)
    lines.append("")
    for name, (title, fn, png) in SECTIONS.items():
        lines += [f"## {title}", ""]
        if name not in results:
            lines += ["Not run in this configuration.", ""]
            continue
        lines += fn(results[name])
        if png:
            lines += ["", f"![{name}]({png})"]
        lines.append("")
    return "\n".join(lines)
