# SPDX-License-Identifier: MIT
"""End to end on the simulator and the method, at a tiny size.

One uninterrupted run and one interrupted-then-resumed run are made once per module and shared
by the tests: they must give the same numbers (seeded, resumable), the report must carry the
paper's numbers beside ours, and ours must be the ones computed from the per-capture arrays.
"""

import json
import re
import shutil

import numpy as np
import pytest

from tofprox.cli import main
from tofprox.evaluate import config_from_dict, run_evaluation
from tofprox.evaluate.report import fmt_rate

#: Smaller than the quick preset: a 45° grid of 4×5×4 poses and a few dozen captures per set.
TINY = {
    "preset": "quick",
    "run": {"seed": 7, "chunk": 16},
    "reference": {"step_deg": [45.0, 45.0, 45.0], "count": [4, 5, 4], "n_frames": 6,
                  "calibration_frames": 10},
    "self_detection": {"n_poses": 48, "subsample": [1, 2]},
    "true_positive": {"n_captures": 33},
    "fov": {"distances_cm": [5.0, 15.0], "repeats": 1},
    "nlos": {"t_values": [1e-4, 1e-2]},
    "roc": {"t_values": [1e-6, 1e-3, 1e-1], "c_values": [2, 4, 8]},
    "ambient": {"n_poses": 12},
}


def _strip(d):
    """Results without the timing fields (which legitimately differ between runs)."""
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k != "runtime_s"}
    if isinstance(d, list):
        return [_strip(v) for v in d]
    return d


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    cfg = config_from_dict(TINY, source="tiny")
    base = tmp_path_factory.mktemp("eval")
    whole = run_evaluation(cfg, base / "whole", progress=False)
    # Interrupted after the FoV experiment; then lose that experiment's result and one of its
    # rendered chunks, as if the process had been killed while rendering it.
    part = base / "part"
    first = run_evaluation(cfg, part, progress=False, stop_after="fov")
    (part / "results" / "fov.json").unlink()
    chunks = sorted((part / "cache" / "fov").glob("chunk-*.npz"))
    assert len(chunks) >= 2
    chunks[-1].unlink()
    resumed = run_evaluation(cfg, part, resume=True, progress=False)
    return cfg, whole, first, resumed


def test_seeded_resumed_run_equals_uninterrupted_run(runs):
    cfg, whole, first, resumed = runs
    assert first.report is None and "fov" in first.computed
    assert set(resumed.resumed) == {"self_detection", "true_positive", "distance"}
    assert "fov" in resumed.computed
    # Compared as JSON text: NaN (an empty distance bin) is equal to itself there.
    assert json.dumps(_strip(resumed.results), sort_keys=True) == \
        json.dumps(_strip(whole.results), sort_keys=True)
    for name in whole.results:
        a = np.load(whole.out / "results" / f"{name}.npz")
        b = np.load(resumed.out / "results" / f"{name}.npz")
        for key in a.files:
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{name}.{key}")


def test_numbers_are_computed_from_the_captures(runs):
    cfg, whole, _, _ = runs
    res = json.loads((whole.out / "results" / "true_positive.json").read_text())
    arr = np.load(whole.out / "results" / "true_positive.npz")
    det = arr["detected"]
    assert res["tpr"]["n"] == cfg["true_positive"]["n_captures"] == det.size
    assert res["tpr"]["k"] == int(det.sum())
    assert np.array_equal(np.isfinite(arr["distance_m"]), det)
    dist = json.loads((whole.out / "results" / "distance.json").read_text())
    ok = np.isfinite(arr["distance_m"])
    mae = np.abs(arr["distance_m"][ok] - arr["truth_m"][ok]).mean() * 100
    assert dist["ours_cm"]["mae"] == pytest.approx(mae)
    report = whole.report.read_text()
    assert fmt_rate(res["tpr"]) in report
    # Per condition, from the per-capture kind / proximity arrays.
    for kind, prox in cfg["true_positive"]["conditions"]:
        mask = (arr["kind"] == kind) & np.isclose(arr["proximity_m"], prox / 100)
        r = res["by_condition"][f"{kind} @ {prox:g} cm"]
        assert (r["k"], r["n"]) == (int(det[mask].sum()), int(mask.sum())), (kind, prox)
    # Self-detection FPR of every cell, from its per-pose detections on the shared rated poses.
    sd = json.loads((whole.out / "results" / "self_detection.json").read_text())
    sd_arr = np.load(whole.out / "results" / "self_detection.npz")
    rated = sd_arr["in_range"]
    assert sd["n_rated"] == int(rated.sum()) > 0
    for row in sd["rows"]:
        hits = sd_arr[f"detected_{row['interpolation']}_s{row['subsample']}"][rated]
        assert (row["fpr"]["k"], row["fpr"]["n"]) == (int(hits.sum()), hits.size), row
        assert fmt_rate(row["fpr"], 4) in report


def test_another_seed_gives_other_captures(runs, tmp_path):
    cfg, whole, _, _ = runs
    other = config_from_dict({**TINY, "run": {"seed": 8, "chunk": 16},
                              "experiments": {"run": ["true_positive"]}})
    run = run_evaluation(other, tmp_path / "o", progress=False)
    a = np.load(whole.out / "results" / "true_positive.npz")["truth_m"]
    b = np.load(run.out / "results" / "true_positive.npz")["truth_m"]
    assert not np.array_equal(a, b)


def test_raising_t_moves_operating_point_the_right_way(runs):
    cfg, whole, _, _ = runs
    roc = whole.results["roc"]
    ts = [r["t"] for r in roc["over_t"]]
    assert ts == sorted(ts)
    for key in ("tpr", "fpr"):
        vals = [r[key]["rate"] for r in roc["over_t"]]
        assert all(b >= a for a, b in zip(vals, vals[1:])), f"{key} over t: {vals}"
        vals = [r[key]["rate"] for r in roc["over_c"]]
        assert all(b <= a for a, b in zip(vals, vals[1:])), f"{key} over c: {vals}"
    # The experiment's own checks must say what the rows say (computed here, independently).
    def mono(rows, key, sign):
        v = [r[key]["rate"] for r in rows]
        return all(sign * (b - a) >= 0 for a, b in zip(v, v[1:]))
    assert roc["checks"] == {"t_up_tpr_non_decreasing": mono(roc["over_t"], "tpr", 1),
                             "t_up_fpr_non_decreasing": mono(roc["over_t"], "fpr", 1),
                             "c_up_tpr_non_increasing": mono(roc["over_c"], "tpr", -1),
                             "c_up_fpr_non_increasing": mono(roc["over_c"], "fpr", -1)}
    # Not only "never the wrong way": over the configured range the points really move.
    fpr_t = [r["fpr"]["rate"] for r in roc["over_t"]]
    assert fpr_t[-1] > fpr_t[0], f"raising t did not raise the FPR: {fpr_t}"
    fpr_c = [r["fpr"]["rate"] for r in roc["over_c"]]
    tpr_c = [r["tpr"]["rate"] for r in roc["over_c"]]
    assert fpr_c[-1] < fpr_c[0] and tpr_c[-1] <= tpr_c[0], (fpr_c, tpr_c)
    # The matched operating point is chosen on robot-only captures: recompute the rule from the
    # stored robot-only detections of the ROC rows it can coincide with, independently.
    mt = roc["matched"]
    assert mt["fpr"]["rate"] <= roc["matched_fpr_target"] or not any(
        r["fpr"]["rate"] <= roc["matched_fpr_target"] for r in roc["over_t"] + roc["over_c"])
    rows_ok = [r for r in roc["over_t"] + roc["over_c"] if r["fpr"]["rate"] <= roc["matched_fpr_target"]]
    assert all(r["fpr"]["rate"] <= mt["fpr"]["rate"] for r in rows_ok)  # nothing more permissive was skipped
    assert sum(roc["object_mix"].values()) == mt["tpr"]["n"] == roc["default"]["tpr"]["n"]
    # The point at the configured (t, c) is the same detector on the same captures wherever it
    # appears: on both sweeps and as the ablation's base row.
    t0, c0 = cfg["method"]["t"], cfg["method"]["c"]
    at_t = next(r for r in roc["over_t"] if r["t"] == t0)
    at_c = next(r for r in roc["over_c"] if r["c"] == c0)
    base = whole.results["ablation"]["rows"]["base"]
    assert at_t["fpr"] == at_c["fpr"] == base["fpr"] and at_t["tpr"] == at_c["tpr"] == base["tpr"]
    arr = np.load(whole.out / "results" / "roc.npz")["over_t"]
    np.testing.assert_array_equal(arr, [[r["fpr"]["rate"], r["tpr"]["rate"]] for r in roc["over_t"]])


def test_report_has_paper_numbers_beside_ours(runs):
    _, whole, _, _ = runs
    text = whole.report.read_text()
    lines = text.splitlines()

    def summary_row(label):
        return next(line for line in lines if line.startswith(f"| {label}"))

    # Each paper number sits in the row of its own quantity, beside ours from the results.
    res = whole.results
    expect = {"TPR, all object captures": ("0.789", fmt_rate(res["true_positive"]["tpr"])),
              "distance MAE (cm)": ("2.08", None),
              "base: TPR / FPR": ("0.789 / 0.002", fmt_rate(res["ablation"]["rows"]["base"]["fpr"])),
              "no preprocessing: TPR / FPR": ("0.785 / 0.002", None),
              "no calibration: TPR / FPR": ("0.996 / 0.917", None),
              "no trimming: TPR / FPR": ("0.938 / 0.706", fmt_rate(res["ablation"]["rows"]["no_trimming"]["fpr"])),
              "ambient fluorescent: FPR base / no preprocessing": ("0.0099 / 0.1089", None),
              "ambient halogen: FPR base / no preprocessing": ("0.1782 / 1.0000", None)}
    for label, (paper, ours) in expect.items():
        row = summary_row(label)
        assert row.rstrip(" |").endswith(paper), (label, row)
        if ours is not None:
            assert ours in row, (label, row)
    abl = whole.results["ablation"]["rows"]
    row = next(line for line in text.splitlines() if line.startswith("| no calibration |"))
    assert fmt_rate(abl["no_calibration"]["fpr"]) in row and "0.917" in row
    amb = whole.results["ambient"]["rows"]
    row = next(line for line in text.splitlines() if line.startswith("| halogen |"))
    assert fmt_rate(amb["halogen"]["base"], 4) in row and "0.1782" in row
    assert re.search(r"runtime of this invocation: \*\*[0-9.]+ s\*\*", text)
    for png in ("self_detection", "true_positive", "distance", "fov", "nlos", "roc"):
        assert (whole.out / f"{png}.png").stat().st_size > 1000


def test_cli_refuses_to_overwrite_and_resumes(runs, tmp_path, capsys):
    cfg, whole, _, _ = runs
    toml = tmp_path / "tiny.toml"
    lines = []
    for section, body in TINY.items():
        if section == "preset":
            continue
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in body.items()]
    toml.write_text('preset = "quick"\n' + "\n".join(lines) + "\n")
    out = tmp_path / "copy"
    shutil.copytree(whole.out, out)
    assert main(["eval", "--config", str(toml), "--out", str(out), "--no-progress"]) == 1
    assert "--resume" in capsys.readouterr().err
    assert main(["eval", "--config", str(toml), "--out", str(out), "--resume",
                 "--no-progress"]) == 0
    assert "0 experiments computed, 9 resumed" in capsys.readouterr().out
    assert main(["eval", "--config", str(toml), "--out", str(out), "--resume", "--quick",
                 "--no-progress"]) == 1
    assert "different configuration" in capsys.readouterr().err


def test_ablation_and_ambient_move_the_way_the_physics_says(runs):
    """Preprocessing undoes a high ambient DC. (No pedestal is simulated any more — the real dark
    bins rule it out — so the no-calibration row is a prediction, rated on the same captures.)"""
    _, whole, _, _ = runs
    abl = whole.results["ablation"]["rows"]
    assert abl["no_calibration"]["fpr"]["n"] == abl["base"]["fpr"]["n"]
    assert abl["no_calibration"]["tpr"]["n"] == abl["base"]["tpr"]["n"]
    ps = whole.results["ablation"]["power_states"]
    assert set(ps["test"]) == {"gain", "shift", "crosstalk_scale"} and ps["test"] != ps["reference"]
    amb = whole.results["ambient"]["rows"]
    dc = [amb[name]["dc_counts"] for name in ("dim_led", "fluorescent", "halogen")]
    assert dc == sorted(dc) and dc[2] > 5 * dc[0], dc  # 940 nm content: LED < fluorescent << halogen
    # Fluorescent light (a DC of tens of counts): preprocessing removes what the reference, swept
    # under dim LEDs, did not see. (Under the halogen guess both saturate: docs/simulator.md.)
    fluo = amb["fluorescent"]
    assert fluo["no_preprocessing"]["rate"] > fluo["base"]["rate"]


def test_cli_reports_a_missing_config_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["eval", "--config", str(tmp_path / "nope.toml"), "--out", str(out),
                 "--no-progress"]) != 0
    err = capsys.readouterr().err
    assert "nope.toml" in err and "does not exist" in err
    assert not out.exists()


def test_fov_rows_at_their_matched_points_match_the_plotted_arrays(runs):
    """The FoV experiment's 1-zone vs 9-zone rows: the plotted array's rows are the named rows
    in order, and a nine-zone row's detections are accounted for zone by zone."""
    _, whole, _, _ = runs
    fov = whole.results["fov"]["matched"]
    arr = np.load(whole.out / "results" / "fov.npz")["matched_by_proximity"]
    assert fov["order"] == ["paper", "tofprox", "paper, 9 zones", "tofprox, 9 zones"]
    for name, rates in zip(fov["order"], arr):
        cell = fov["rows"][name]
        assert list(rates) == [r["rate"] for r in cell["by_proximity_cm"].values()], name
        if name.endswith("9 zones"):
            assert sum(cell["detections_per_zone"]) == sum(r["k"] for r in cell["by_proximity_cm"].values())
