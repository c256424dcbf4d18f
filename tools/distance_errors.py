#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Where tofprox's distance error on the evaluation comes from (a diagnostic; nothing is fitted).

Reads a finished ``tofprox eval --method both`` directory (full or quick preset, default config),
runs tofprox's detector at its matched operating point on the object captures, and splits the
error of the closest segment (distance - truth, truth = the object's closest point to the sensor)
into:

* **quantisation**: the integer peak with its planar map (``subbin_position`` off) against the
  sub-bin position with its own planar map (on, the default);
* **noise**: the sub-bin position of the measured excess against that of the *noiseless* excess
  (the simulator's mean frame with the object minus the one without, same pose and power-up);
* **wrong peak**: the segment's peak more than 1.5 bins from the noiseless excess's maximum;
* **truth definition**: what is left with the noiseless position: the object's return peaks
  elsewhere than at its closest point (an extended object, a closest point outside the zone's
  field of view or before the detection bins). Rows where that alone exceeds 2 cm are counted.

Usage: .venv/bin/python tools/distance_errors.py DIR
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace

import numpy as np

from tofprox.errors import ConfigError
from tofprox.evaluate import default_config_path, load_config
from tofprox.evaluate.context import Context
from tofprox.evaluate.store import OutputStore, code_fingerprint
from tofprox.method import DetectionParams, TofproxParams, make_detector
from tofprox.method._excess import subbin_position


def _closest(batch):
    tab = batch.segment_table
    lead = np.r_[True, tab.row[1:] != tab.row[:-1]] if len(tab.row) else np.zeros(0, dtype=bool)
    return tab.row[lead], tab.peak_bin[lead], tab.peak_position[lead], tab.distance_m[lead]


def _noiseless_excess(ctx: Context, caps, rows: np.ndarray) -> np.ndarray:
    """(K, 128) mean counts the object adds (minus the robot return it shadows) in rows."""
    from tofprox.sim import paper_object, place_on_link
    from tofprox.sim.objects import footprint_lateral

    setup = ctx.setups["main"]
    scene = ctx.sim._scene(setup.finish)
    power = ctx.sim.power_state(setup.power_ups[1])
    scen = caps.scen
    placed = []
    for i in rows.tolist():
        dist = float(scen.distance_m[i])
        lateral = footprint_lateral(dist, scene.world.mount) if ctx.cfg["scene"]["in_footprint"] else 0.0
        placed.append(place_on_link(paper_object(str(scen.kind[i])), dist, float(scen.proximity_m[i]),
                                    lateral=lateral, mount=scene.world.mount)[0])
    kw = {"power": power, "ambient": setup.lighting, "three_bounce": setup.three_bounce}
    q = scen.q[rows]
    return (scene.render_mean_rows(q, placed, **kw)[:, 0] - scene.render_mean(q, objects=(), **kw)[:, 0])


def _stats(e: np.ndarray) -> str:
    if not len(e):
        return "| 0 | – | – | – |"
    return f"| {len(e)} | {np.abs(e).mean() * 100:.3f} | {e.mean() * 100:+.3f} | {np.median(np.abs(e)) * 100:.3f} |"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    out = argv[1]
    try:
        sb = json.loads(open(f"{out}/results/side_by_side.json").read())["rows"]["tofprox"]
    except (OSError, KeyError, json.JSONDecodeError) as exc:
        print(f"error: {out} holds no finished side-by-side of tofprox ({exc}); "
              "run `tofprox eval --method both --out DIR` first", file=sys.stderr)
        return 2
    manifest = json.loads(open(f"{out}/manifest.json").read())
    cfg = load_config(default_config_path(), force_quick=manifest.get("preset") == "quick").with_detector("both")
    try:
        store = OutputStore(out, cfg.digest(), cfg.data, cfg.preset, True, code=code_fingerprint())
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    ctx = Context(cfg, store, progress=False, workers=1)
    caps = ctx.captures("tpr")
    model, calib = ctx.model(), ctx.calibration()
    base = DetectionParams(t=sb["t"], c=sb["c"], interpolation=cfg["method"]["interpolation"])
    on = TofproxParams(base=base)
    det = make_detector("tofprox", model, on, calib)
    H = caps.counts.astype(float)
    rows, peak, pos, dist = _closest(det.detect(H, caps.scen.q))
    rows_i, _, _, dist_i = _closest(make_detector("tofprox", model, replace(on, subbin_position=False),
                                                  calib).detect(H, caps.scen.q))
    assert np.array_equal(rows, rows_i), "the position estimator changed which frames detect"
    n_caps = len(caps.truth_m)
    first = det._first
    every = np.arange(n_caps)
    _, mu, _, _ = det.expected(H, caps.scen.q)
    clean_all = _noiseless_excess(ctx, caps, every)[:, first:first + mu.shape[1]]
    kc_all = np.argmax(clean_all, axis=1)
    pos_clean_all = np.array([subbin_position(clean_all[j], kc_all[j]) for j in every]) + first
    to_m = on.bin_to_distance.distance_m
    unseen_all = np.abs(to_m(pos_clean_all) - caps.truth_m) > 0.02
    truth = caps.truth_m[rows]
    e_sub, e_int, e_clean = dist - truth, dist_i - truth, to_m(pos_clean_all[rows]) - truth
    wrong = np.abs(peak - (kc_all[rows] + first)) > 1.5
    unseen = unseen_all[rows]
    kind, dd = caps.scen.kind[rows], caps.scen.distance_m[rows]
    sp = json.loads(open(f"{out}/results/side_by_side.json").read())["rows"].get("paper")
    paper = None
    if sp is not None:
        pbase = DetectionParams(t=sp["t"], c=sp["c"], interpolation=cfg["method"]["interpolation"])
        prow, _, _, pdist = _closest(make_detector("paper", model, pbase, calib).detect(H, caps.scen.q))
        paper = (pdist - caps.truth_m[prow], unseen_all[prow], sp)

    print(f"tofprox at its matched point (t {base.t:g}, c {base.c}): {len(rows)} of {n_caps} "
          f"object captures detected; cm\n")
    print("| rows | estimator | n | MAE | bias | median abs |\n|---|---|---:|---:|---:|---:|")
    subsets = (("all", lambda u: np.ones(len(u), dtype=bool)), ("truth seen (clean error <= 2 cm)", np.logical_not),
               ("truth unseen (clean error > 2 cm)", lambda u: u))
    for label, pick in subsets:
        sel = pick(unseen)
        for name, e in (("integer peak, PLANAR_MAP", e_int), ("sub-bin, PLANAR_MAP_GAUSSIAN", e_sub),
                        ("sub-bin of noiseless excess", e_clean)):
            print(f"| {label} | {name} " + _stats(e[sel]))
        if paper is not None:
            pe, pu, spp = paper
            print(f"| {label} | the paper's method (t {spp['t']:g}, c {spp['c']}) " + _stats(pe[pick(pu)]))
    print(f"\nwrong peak (> 1.5 bins from the noiseless excess's maximum): {int(wrong.sum())}; "
          f"truth unseen: {int(unseen.sum())} ({', '.join(f'{k} {int((unseen & (kind == k)).sum())}' for k in np.unique(kind))})")
    share = np.abs(e_sub[unseen]).sum() / np.abs(e_sub).sum() if np.abs(e_sub).sum() else 0.0
    print(f"share of the sub-bin MAE from truth-unseen rows: {share:.2f}\n")
    print("| object / distance | n | integer MAE | sub-bin MAE | sub-bin bias | noiseless MAE |\n|---|---:|---:|---:|---:|---:|")
    groups = [(str(k), kind == k) for k in np.unique(kind)]
    groups += [(f"{lo * 100:.0f}–{lo * 100 + 5:.0f} cm", (dd >= lo) & (dd < lo + 0.05)) for lo in np.arange(0.0, 0.30, 0.05)]
    for label, sel in groups:
        if sel.any():
            print(f"| {label} | {int(sel.sum())} | {np.abs(e_int[sel]).mean() * 100:.2f} | "
                  f"{np.abs(e_sub[sel]).mean() * 100:.2f} | {e_sub[sel].mean() * 100:+.2f} | "
                  f"{np.abs(e_clean[sel]).mean() * 100:.2f} |")
    ctx.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
