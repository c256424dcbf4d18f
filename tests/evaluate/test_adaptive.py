# SPDX-License-Identifier: MIT
"""The evaluation's adaptive-sweep rows (tofprox.evaluate.adaptive) on the quick preset: the
adaptive model is the model of the planned poses' own frames, nothing else, and its rows are
scored at the matched point on the same captures as the full grid's."""

import numpy as np
import pytest

from tofprox.evaluate import config_from_dict
from tofprox.evaluate.adaptive import adaptive_model, adaptive_rows, adaptive_target, report_lines
from tofprox.evaluate.context import Context
from tofprox.evaluate.rows import Row
from tofprox.evaluate.side_by_side import _score
from tofprox.evaluate.store import OutputStore
from tofprox.method import ReferenceModel

BUDGET = 60


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    cfg = config_from_dict({"preset": "quick", "side_by_side": {"adaptive_budget": BUDGET}})
    out = tmp_path_factory.mktemp("adaptive")
    c = Context(cfg, OutputStore(out, cfg.digest(), cfg.data, cfg.preset, False), progress=False)
    yield c
    c.close()


def test_adaptive_model_is_the_model_of_the_planned_poses(ctx):
    model, rounds = adaptive_model(ctx, BUDGET)
    full = ctx.model()
    planned = [i for r in rounds for i in r]
    assert len(planned) == len(set(planned)) == BUDGET == len(model.J)
    assert model.grid is None and model.default_method == "delaunay"
    # Round 0 is the coarse grid (every 3rd value per joint plus the last): the box's corners.
    lo, hi = full.J.min(axis=0), full.J.max(axis=0)
    corners = full.J[rounds[0]]
    assert np.allclose(corners.min(axis=0), lo) and np.allclose(corners.max(axis=0), hi)
    assert 0 in rounds[0] and np.array_equal(model.j1, full.j1)
    # The same statistics as a model built from scratch from those poses' rendered frames.
    idx = sorted(planned)
    frames = ctx._sweep(ctx.setups["main"])["counts"][idx]
    ref = ReferenceModel.from_arrays(full.J[idx], frames, joint_indices=full.joint_indices, grid=None)
    np.testing.assert_array_equal(model.J, ref.J)
    np.testing.assert_allclose(model.M, ref.M, rtol=1e-12, atol=0)
    np.testing.assert_allclose(model.V, ref.V, rtol=1e-12, atol=0)


def test_adaptive_rows_are_matched_on_the_same_captures(ctx):
    pos, neg = ctx.captures("tpr"), ctx.captures("robot_only")
    # The full grid's rows are side_by_side's, passed through; the paper's is scored here (the
    # tofprox detector's full-grid search is the side-by-side test's cost, not this one's).
    paper_full = _score(ctx, Row("paper"), pos, neg)
    numbers = {"methods": ["paper", "tofprox"], "rows": {"paper": paper_full, "tofprox": paper_full}}
    a = adaptive_rows(ctx, numbers)
    numbers["adaptive"] = a
    assert a["n_poses"] == BUDGET and sum(a["rounds"]) == BUDGET
    label = a["full_label"]
    assert set(a["rows"]) == {f"paper, {label}", f"tofprox, {label}", f"paper, adaptive {BUDGET}",
                              f"tofprox, adaptive {BUDGET}"}
    for name, row in a["rows"].items():
        assert row["fpr"]["n"] == len(neg.scen) and row["tpr"]["n"] == len(pos.scen), name
        if row["reached"]:
            assert row["fpr"]["rate"] <= 0.002, name
    assert a["rows"][f"paper, {label}"]["tpr"] == numbers["rows"]["paper"]["tpr"]
    # Inside the coarse grid's box: no object capture is out of the adaptive model's range.
    assert a["rows"][f"tofprox, adaptive {BUDGET}"]["out_of_range"] == 0
    (target,) = adaptive_target(numbers).values()
    gain = a["rows"][f"tofprox, adaptive {BUDGET}"]["tpr"]["rate"] - a["rows"][f"paper, {label}"]["tpr"]["rate"]
    assert target["value"] == pytest.approx(gain * 100)
    text = "\n".join(report_lines(a))
    assert f"| tofprox, adaptive {BUDGET} | {BUDGET} |" in text and f"--budget {BUDGET}" in text


def test_no_adaptive_rows_at_budget_zero(ctx, monkeypatch):
    monkeypatch.setitem(ctx.cfg["side_by_side"], "adaptive_budget", 0)
    assert adaptive_rows(ctx, {"methods": ["paper"], "rows": {}}) is None
    assert adaptive_target({"methods": ["paper", "tofprox"], "adaptive": None}) == {}
    assert report_lines(None) == []
