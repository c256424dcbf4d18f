# SPDX-License-Identifier: MIT
"""The side-by-side experiment on the quick preset: the paper's method and tofprox's detector on
the same frames, each at its own matched operating point.

Two runs of the quick preset (three experiments each): ``--method both`` and ``--method paper``.
The paper's rows of the first must equal the paper-only run's exactly (the same frames, the same
method: adding tofprox's detector changes nothing about the paper's numbers), and an output
directory of one method must not be resumed as another's.
"""

import json

import numpy as np
import pytest

from tofprox.cli import main
from tofprox.errors import ConfigError
from tofprox.evaluate import config_from_dict, run_evaluation
from tofprox.method import FEATURES, LATENCY_PRESETS

RUN = {"experiments": {"run": ["true_positive", "roc", "side_by_side"]}}


def _same(a: dict, b: dict) -> bool:
    """Equal numbers (as JSON text: NaN equals itself there), the run time (top level) left out."""
    def text(d: dict) -> str:
        return json.dumps({k: v for k, v in d.items() if k != "runtime_s"}, sort_keys=True)
    return text(a) == text(b)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("sbs")
    both_cfg = config_from_dict(RUN, force_quick=True)
    assert both_cfg["method"]["detector"] == "both", "the report's default is both detectors"
    both = run_evaluation(both_cfg, base / "both", progress=False)
    paper = run_evaluation(both_cfg.with_detector("paper"), base / "paper", progress=False)
    return both, paper


def test_both_methods_have_rows_at_their_own_matched_point(runs):
    both, _ = runs
    sb = both.results["side_by_side"]
    assert set(sb["rows"]) == {"paper", "tofprox", "paper, 9 zones", "tofprox, 9 zones"}
    roc = both.results["roc"]
    for name, row in sb["rows"].items():
        # Matched on the robot-only captures: their FPR is at most the target when reached (the
        # paper's method fused over nine zones need not reach it on the quick preset's 30° grid).
        assert row["reached"] or name == "paper, 9 zones", name
        assert row["fpr"]["rate"] <= 0.002 or not row["reached"]
        assert row["fpr"]["n"] == roc["matched"]["fpr"]["n"]
        assert row["tpr"]["n"] == both.results["true_positive"]["tpr"]["n"]
        assert row["halogen_fpr"]["n"] > 0 and row["mae_cm"]["n"] == row["tpr"]["k"]
        assert row["halogen_tpr"]["n"] == row["tpr"]["n"]
    # The paper's side-by-side row is the roc experiment's matched point (same search, same frames).
    p = sb["rows"]["paper"]
    assert (p["t"], p["c"]) == (roc["matched"]["t"], roc["matched"]["c"])
    assert p["tpr"] == roc["matched"]["tpr"]
    assert set(sb["coarse"]["rows"]) == {f"{r}, {g}" for r in sb["rows"] for g in ("full", "coarse")}
    assert set(sb["ablation"]) == {"none", "all", *(f"{f} only" for f in FEATURES)}
    # With every feature off tofprox's detector is the paper's method: the same TPR and FPR at
    # the same (t, c) as the paper's ROC over t (at the configured c, as the ablation).
    none = sb["ablation"]["none"]
    same_t = [r for r in roc["over_t"] if r["t"] == none["t"] and r["c"] == none["c"]]
    assert len(same_t) == 1
    assert (none["tpr"]["k"], none["fpr"]["k"]) == (same_t[0]["tpr"]["k"], same_t[0]["fpr"]["k"])
    assert set(sb["temporal"]["presets"]) == {str(k) for k in LATENCY_PRESETS}
    # The targets are judged for tofprox's full detector (nine zones) and for its centre zone.
    assert set(sb["targets"]) == {"tofprox, 9 zones vs paper", "tofprox (centre zone) vs paper"}
    for t in sb["targets"].values():
        assert set(t) >= {"TPR gain over the paper's method (points)", "halogen FPR, tofprox"}
    gain = sb["targets"]["tofprox, 9 zones vs paper"]["TPR gain over the paper's method (points)"]
    assert gain["value"] == pytest.approx(
        100 * (sb["rows"]["tofprox, 9 zones"]["tpr"]["rate"] - p["tpr"]["rate"]))
    # A nine-zone row reads the same object captures; its centre zone alone detects at most
    # what the fused row does, and the zones it names account for every fused detection.
    nine = sb["rows"]["tofprox, 9 zones"]
    assert nine["by_zone"]["centre_zone_tpr"]["k"] <= nine["tpr"]["k"]
    assert sum(nine["by_zone"]["detections_per_zone"]) == nine["tpr"]["k"]
    text = both.report.read_text()
    assert "## 9. Side by side" in text and "| tofprox |" in text and "| paper |" in text
    assert "| tofprox, 9 zones |" in text and "tofprox, 9 zones vs paper: value" in text


def test_paper_rows_equal_the_paper_only_run(runs):
    both, paper = runs
    a, b = both.results["side_by_side"], paper.results["side_by_side"]
    assert set(b["rows"]) == {"paper", "paper, 9 zones"} and "ablation" not in b and "targets" not in b
    for row in b["rows"]:
        assert _same(a["rows"][row], b["rows"][row])
        for key in (f"{row}, full", f"{row}, coarse"):
            assert _same(a["coarse"]["rows"][key], b["coarse"]["rows"][key])
        assert _same(a["temporal"][row], b["temporal"][row])
    # The paper's own experiments are untouched by adding tofprox's detector.
    for name in ("true_positive", "roc"):
        assert _same(both.results[name], paper.results[name]), name
        x = np.load(both.out / "results" / f"{name}.npz")
        y = np.load(paper.out / "results" / f"{name}.npz")
        for key in x.files:
            np.testing.assert_array_equal(x[key], y[key], err_msg=f"{name}.{key}")


def test_resume_with_another_method_is_refused(runs, tmp_path, capsys):
    both, paper = runs
    before = sorted(p.name for p in (both.out / "results").iterdir())
    cfg = config_from_dict(RUN, force_quick=True)
    with pytest.raises(ConfigError, match="different configuration"):
        run_evaluation(cfg.with_detector("tofprox"), both.out, resume=True, progress=False)
    with pytest.raises(ConfigError, match="different configuration"):
        run_evaluation(cfg, paper.out, resume=True, progress=False)
    assert sorted(p.name for p in (both.out / "results").iterdir()) == before
    toml = tmp_path / "sbs.toml"
    toml.write_text('preset = "quick"\n[experiments]\nrun = ' + json.dumps(RUN["experiments"]["run"]) + "\n")
    cli = ["eval", "--config", str(toml), "--quick", "--out", str(paper.out), "--resume", "--no-progress"]
    assert main(cli + ["--method", "both"]) == 1
    assert "different configuration" in capsys.readouterr().err
    assert main(cli + ["--method", "paper"]) == 0
    assert "0 experiments computed, 3 resumed" in capsys.readouterr().out


def test_unknown_method_is_a_config_error(capsys):
    with pytest.raises(ConfigError, match="method.detector"):
        config_from_dict({"method": {"detector": "best"}})
    with pytest.raises(ConfigError, match="--method"):
        config_from_dict({}).with_detector("best")
