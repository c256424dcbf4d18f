# SPDX-License-Identifier: MIT
"""PNG plots of the experiment results (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

__all__ = ["PLOTTERS"]

Numbers = dict[str, Any]
Arrays = dict[str, np.ndarray]


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_self_detection(num: Numbers, arr: Arrays, out: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for interp in dict.fromkeys(r["interpolation"] for r in num["rows"]):
        rows = sorted((r for r in num["rows"] if r["interpolation"] == interp),
                      key=lambda r: r["n_reference_poses"])
        x = [r["n_reference_poses"] for r in rows]
        y = [r["fpr"]["rate"] for r in rows]
        err = [[r["fpr"]["rate"] - r["fpr"]["lo"] for r in rows],
               [r["fpr"]["hi"] - r["fpr"]["rate"] for r in rows]]
        label = "linear (Kuhn)" if interp == "kuhn" else interp
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label)
        for r in rows:
            ax.annotate(f"{r['step_deg'][0]:g}°", (r["n_reference_poses"], r["fpr"]["rate"]),
                        textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("reference poses (grid subsampled per dimension)")
    ax.set_ylabel("self-detection rate (FPR)")
    ax.set_title(f"Self-detection, {num['n_rated']} robot-only poses")
    ax.legend()
    return [_save(fig, out / "self_detection.png")]


def plot_true_positive(num: Numbers, arr: Arrays, out: Path) -> list[Path]:
    edges = np.asarray(num["distance_edges_cm"])
    mid = (edges[:-1] + edges[1:]) / 2
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for kind, rates in num["by_object_distance"].items():
        y = [r["rate"] for r in rates]
        ax.plot(mid, y, marker="o", label=kind)
    ax.set_xlabel("distance from sensor (cm)")
    ax.set_ylabel("true positive rate")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"TPR {num['tpr']['rate']:.3f} over {num['tpr']['n']} captures")
    ax.legend(fontsize=8)
    return [_save(fig, out / "true_positive.png")]


def plot_distance(num: Numbers, arr: Arrays, out: Path) -> list[Path]:
    truth = arr["truth_m"] * 100
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharex=True, sharey=True)
    for ax, key, title in ((axes[0], "ours_m", "A. our method"),
                           (axes[1], "baseline_m", "B. on-chip baseline (best of two)")):
        est = arr[key] * 100
        kinds = arr["kind"]
        for kind in dict.fromkeys(kinds):
            m = kinds == kind
            ax.scatter(truth[m], est[m], s=10, label=kind)
        lim = [0, max(30.0, float(np.nanmax(truth)) + 2)]
        ax.plot(lim, lim, "k--", lw=0.8)
        mae = num["ours_cm" if key == "ours_m" else "baseline_cm"]["mae"]
        ax.set_title(f"{title}\nMAE {mae:.2f} cm")
        ax.set_xlabel("actual distance (cm)")
    axes[0].set_ylabel("estimated distance (cm)")
    axes[0].legend(fontsize=7)
    return [_save(fig, out / "distance.png")]


def plot_fov(num: Numbers, arr: Arrays, out: Path) -> list[Path]:
    keys = [k for k in arr if k.startswith("heat_")]
    names = num.get("matched", {}).get("order", [])
    extra = 1 if names and "matched_by_proximity" in arr else 0
    fig, axes = plt.subplots(1, len(keys) + extra, figsize=(4 * (len(keys) + extra), 3.4),
                             squeeze=False, layout="constrained")
    if extra:
        ax = axes[0, -1]
        for name, rates in zip(names, arr["matched_by_proximity"]):
            ax.plot(num["proximities_cm"], rates, "o-" if "zones" in name else "s--", label=name)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("proximity to arm (cm)")
        ax.set_ylabel("detection rate at matched FPR ≤ 0.002")
        ax.set_title("1 zone vs 9 zones fused")
        ax.legend(fontsize=7)
        axes = axes[:, :-1]
    for ax, key in zip(axes[0], keys):
        im = ax.imshow(arr[key], origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(num["distances_cm"])), [f"{d:g}" for d in num["distances_cm"]])
        ax.set_yticks(range(len(num["proximities_cm"])), [f"{p:g}" for p in num["proximities_cm"]])
        ax.set_xlabel("distance from sensor (cm)")
        ax.set_ylabel("proximity to arm (cm)")
        ax.set_title(key.removeprefix("heat_"))
    fig.colorbar(im, ax=axes[0].tolist(), label="detection rate")
    fig.savefig(out / "fov.png", dpi=110)
    plt.close(fig)
    return [out / "fov.png"]


def plot_nlos(num: Numbers, arr: Arrays, out: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for name, rates in num["curves"].items():
        ax.plot(num["t_values"], [r["rate"] for r in rates], marker="o",
                label=name.replace("_", " "))
    ax.set_xscale("log")
    ax.set_xlabel("threshold t")
    ax.set_ylabel("false positive rate")
    ax.set_title("NLOS objects (outside FoV) vs robot alone")
    ax.legend(fontsize=7)
    return [_save(fig, out / "nlos.png")]


def plot_roc(num: Numbers, arr: Arrays, out: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(5, 4))
    for key, var, marker in (("over_t", "t", "o"), ("over_c", "c", "s")):
        rows = num[key]
        x = [r["fpr"]["rate"] for r in rows]
        y = [r["tpr"]["rate"] for r in rows]
        ax.plot(x, y, marker=marker, label=f"vary {var}")
        for r, xi, yi in zip(rows, x, y):
            ax.annotate(f"{r[var]:g}", (xi, yi), textcoords="offset points", xytext=(3, -8),
                        fontsize=6)
    if "paper_point" in num:
        p = num["paper_point"]
        ax.plot([p["fpr"]], [p["tpr"]], "k*", markersize=11, label="paper (t 0.001, c 4, its data)")
    if "matched" in num:
        m = num["matched"]
        ax.plot([m["fpr"]["rate"]], [m["tpr"]["rate"]], "rD", markersize=7,
                label=f"matched FPR ≤ {num['matched_fpr_target']} (t {m['t']:g}, c {m['c']})")
    ax.set_xscale("symlog", linthresh=1e-3)
    ax.set_xlabel("false positive rate (robot-only poses)")
    ax.set_ylabel("true positive rate")
    ax.set_title("Operating points over t and c")
    ax.legend(fontsize=7)
    return [_save(fig, out / "roc.png")]


PLOTTERS = {
    "self_detection": plot_self_detection,
    "true_positive": plot_true_positive,
    "distance": plot_distance,
    "fov": plot_fov,
    "nlos": plot_nlos,
    "roc": plot_roc,
}
