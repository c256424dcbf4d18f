# SPDX-License-Identifier: MIT
"""The evaluation over the mount band: one full run per mount, headline figures with their band.

The mount is a declared uncertainty (docs/simulator.md "Mount"): the nominal mount and the band
in the ``[mount]`` section are each evaluated with the same seed, in parallel over local cores
(:class:`concurrent.futures.ProcessPoolExecutor`; every run is seeded, so the results are the
same as a serial run's), and ``band.md`` lists every headline figure as nominal [min – max].
"""

from __future__ import annotations

import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from tofprox.evaluate.config import EvalConfig
from tofprox.evaluate.runner import run_evaluation
from tofprox.evaluate.store import atomic_write_bytes

__all__ = ["BandRun", "headline", "run_band", "render_band", "nominal_by_rule", "PAPER_SELF_DETECTION_FPR"]

#: The paper's self-detection rate at its defaults on the 15° grid with linear interpolation (§V-B).
PAPER_SELF_DETECTION_FPR = 0.002
_RULE_KEY = "self-detection FPR, kuhn, full grid"
_COARSE_KEY = "self-detection FPR, kuhn, coarsest grid"


def nominal_by_rule(figures: list[dict[str, float]]) -> int:
    """Index of the mount the docs' rule picks (docs/simulator.md "Mount").

    Eligible: mounts that show the paper's qualitative self-detection finding — the rate rises
    as the grid coarsens (coarsest > full grid, linear interpolation), i.e. the readings depend
    on the wrist joints at all (all mounts if none does, or if no coarse grid was run). Among
    them, the one whose full-grid rate (paper's t and c) is closest to the paper's 0.002 on a
    log scale (offset 10⁻³ so that 0 is finite); ties go to the earlier mount."""
    def gap(f: dict[str, float]) -> float:
        fpr = f.get(_RULE_KEY, float("nan"))
        return abs(math.log10((fpr + 1e-3) / (PAPER_SELF_DETECTION_FPR + 1e-3))) if fpr == fpr else math.inf

    eligible = [i for i, f in enumerate(figures) if f.get(_COARSE_KEY, -1.0) > f.get(_RULE_KEY, math.inf)]
    pool = eligible or list(range(len(figures)))
    return min(pool, key=lambda i: (round(gap(figures[i]), 9), i))


@dataclass
class BandRun:
    """Per-mount headline figures (index 0 = the nominal mount) and where they were written."""

    out: Path
    mounts: list[dict[str, float]]
    figures: list[dict[str, float]] = field(default_factory=list)
    report: Path | None = None


def headline(results: dict[str, dict]) -> dict[str, float]:
    """The headline figures of one run (rates as fractions, MAE in cm), NaN-free keys only."""
    out: dict[str, float] = {}
    if "true_positive" in results:
        out["TPR, paper's (t, c)"] = results["true_positive"]["tpr"]["rate"]
    if "roc" in results and "matched" in results["roc"]:
        r = results["roc"]
        out["FPR, paper's (t, c)"] = r["default"]["fpr"]["rate"]
        out["TPR at matched FPR ≤ 0.002"] = r["matched"]["tpr"]["rate"]
        out["FPR at the matched point"] = r["matched"]["fpr"]["rate"]
    if "self_detection" in results:
        rows = results["self_detection"]["rows"]
        for x in rows:
            if x["subsample"] == 1:
                out[f"self-detection FPR, {x['interpolation']}, full grid"] = x["fpr"]["rate"]
        coarse = max(x["subsample"] for x in rows)
        for x in rows:
            if x["subsample"] == coarse and coarse > 1 and x["interpolation"] == "kuhn":
                out[_COARSE_KEY] = x["fpr"]["rate"]
    if "distance" in results:
        out["distance MAE (cm)"] = results["distance"]["ours_cm"]["mae"]
    if "ablation" in results:
        for name, x in results["ablation"]["rows"].items():
            out[f"{name.replace('_', ' ')}: FPR"] = x["fpr"]["rate"]
    if "side_by_side" in results:
        sb = results["side_by_side"]
        for name, x in sb["rows"].items():
            out[f"{name}: TPR at its matched FPR"] = x["tpr"]["rate"]
            out[f"{name}: FPR at its matched point"] = x["fpr"]["rate"]
            out[f"{name}: distance MAE (cm)"] = x["mae_cm"]["mae"]
            out[f"{name}: halogen FPR"] = x["halogen_fpr"]["rate"]
            out[f"{name}: halogen TPR"] = x["halogen_tpr"]["rate"]
        for name, x in sb["coarse"]["rows"].items():
            out[f"{name} grid: TPR at its matched FPR"] = x["tpr"]["rate"]
        for lat in sb["temporal"]["presets"]:
            for name in sb["rows"]:
                cell = sb["temporal"][name][lat]
                out[f"{name}, {lat}-frame latency: FPR"] = cell["fpr"]["rate"]
                out[f"{name}, {lat}-frame latency: TPR"] = cell["tpr"]["rate"]
        for pair, tgts in sb.get("targets", {}).items():
            for name, t in tgts.items():
                out[f"target ({pair}) {name}: value"] = t["value"]
                out[f"target ({pair}) {name}: met (1/0)"] = float(t["met"])
    return out


def _one(args: tuple[EvalConfig, str, bool]) -> dict[str, Any]:
    cfg, out, resume = args
    run = run_evaluation(cfg, out, resume=resume, progress=False)
    return run.results


def run_band(cfg: EvalConfig, out: str | Path, workers: int | None = None, resume: bool = False,
             progress: bool = True) -> BandRun:
    """Evaluate the nominal mount and every band mount; write ``out/band.md``.

    ``workers`` processes (default: all local cores; 1 = serial in this process). Each mount's
    run goes to ``out/mount-<i>`` (0 = nominal).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mounts = [cfg.mount()] + [dict(m) for m in cfg["mount"]["band"]]
    jobs = [(cfg.with_mount(m), str(out / f"mount-{i}"), resume) for i, m in enumerate(mounts)]
    workers = max(1, min(len(jobs), workers or os.cpu_count() or 1))
    bar = tqdm(total=len(jobs), desc="mounts", unit="mount", disable=not progress)
    if workers == 1:
        results = []
        for job in jobs:
            results.append(_one(job))
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = []
            for res in pool.map(_one, jobs):
                results.append(res)
                bar.update(1)
    bar.close()
    run = BandRun(out, mounts, [headline(r) for r in results])
    text = render_band(run)
    run.report = out / "band.md"
    atomic_write_bytes(run.report, lambda f: f.write(text.encode()))
    atomic_write_bytes(out / "band.json", lambda f: f.write(json.dumps(
        {"mounts": mounts, "figures": run.figures}, indent=1, sort_keys=True).encode()))
    return run


def render_band(run: BandRun) -> str:
    """``band.md``: each headline figure at the nominal mount with its [min – max] over all mounts."""
    def mount_label(m: dict) -> str:
        return (f"x {m['x_m'] * 100:g} cm, height {m['height_m'] * 100:g} cm, tilt {m['tilt_deg']:g}°, "
                f"yaw {m['yaw_deg']:g}°")

    lines = ["# tofprox evaluation over the mount band", "",
             "The mount is a declared uncertainty (docs/simulator.md \"Mount\"). Mount 0 is the nominal one.", ""]
    lines += [f"- mount {i}: {mount_label(m)} (`mount-{i}/report.md`)" for i, m in enumerate(run.mounts)]
    pick = nominal_by_rule(run.figures)
    lines += ["", "Mount rule (among mounts whose self-detection FPR rises as the grid coarsens, the one "
              f"whose full-grid FPR is closest to the paper's {PAPER_SELF_DETECTION_FPR}): "
              f"**mount {pick}**" + (" (the configured nominal)." if pick == 0 else
                                      " — not the configured nominal; set [mount].nominal to it.")]
    lines += ["", "| figure | nominal | band [min – max] | per mount |", "|---|---:|---|---|"]
    for key in run.figures[0]:
        vals = [f.get(key, float("nan")) for f in run.figures]
        lines.append(f"| {key} | {vals[0]:.3f} | [{min(vals):.3f} – {max(vals):.3f}] | "
                     + " / ".join(f"{v:.3f}" for v in vals) + " |")
    return "\n".join(lines) + "\n"
