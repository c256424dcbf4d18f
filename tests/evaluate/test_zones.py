# SPDX-License-Identifier: MIT
"""All nine zones in the evaluation: the same frames as the one-zone rows, one model and one
calibration per zone, fusion into the closest object, and the fused row's matched point.

Everything runs on a tiny simulated setup (45° grid, a few dozen captures) through a
:class:`Context`, the way ``tofprox eval`` does.
"""

import numpy as np
import pytest

from tofprox.errors import ConfigError
from tofprox.evaluate import bridge, config_from_dict
from tofprox.evaluate.context import Context
from tofprox.evaluate.rows import Row, matched_point, rows
from tofprox.evaluate.scenarios import stream_rng
from tofprox.evaluate.store import OutputStore
from tofprox.method import DetectionParams, TofproxParams, make_detector

TINY = {
    "preset": "quick",
    "run": {"seed": 11, "chunk": 32},
    "reference": {"step_deg": [45.0, 45.0, 45.0], "count": [4, 5, 4], "n_frames": 6,
                  "calibration_frames": 10},
    "self_detection": {"n_poses": 64, "subsample": [1]},
    "true_positive": {"n_captures": 33},
    "roc": {"t_values": [1e-6, 1e-3, 1e-1], "c_values": [2, 4, 8]},
}


def _context(tmp_path, raw=TINY, name="out"):
    cfg = config_from_dict(raw, source="tiny")
    store = OutputStore(tmp_path / name, cfg.digest(), cfg.data, cfg.preset, resume=False)
    return Context(cfg, store, progress=False)


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return _context(tmp_path_factory.mktemp("zones"))


def test_centre_zone_of_a_nine_zone_render_is_the_one_zone_frame(ctx):
    caps = ctx.captures("tpr")
    q, scen = caps.scen.q[:8], caps.scen.subset(np.arange(8))
    kw = {"lighting": "fluorescent", "finish": "taped", "power_up": 1, "three_bounce": True,
          "n_frames": 3}
    one = ctx.sim.render(q, scen, rng=stream_rng(1, "x"), zones=1, **kw)
    nine = ctx.sim.render(q, scen, rng=stream_rng(1, "x"), zones=9, **kw)
    assert nine["zones"].shape == (8, 3, 9, 128)
    np.testing.assert_array_equal(nine["zones"][:, :, bridge.CENTRE_ZONE], one["counts"])
    np.testing.assert_array_equal(nine["truth_m"], one["truth_m"])
    # The other zones are other frames: they see other parts of the scene.
    assert not np.array_equal(nine["zones"][:, :, 3], one["counts"])
    # The data sets the nine-zone rows read hold every zone, centre zone = counts.
    np.testing.assert_array_equal(caps.zones[:, bridge.CENTRE_ZONE], caps.counts)


@pytest.mark.parametrize("detector", ["paper", "tofprox"])
def test_fusion_is_the_closest_of_each_zone_alone(ctx, detector):
    neg, pos = ctx.captures("robot_only"), ctx.captures("tpr")
    models, calibs = ctx.zone_models(), ctx.zone_calibrations()
    assert sorted(models) == list(range(9)) and models[4] is ctx.model()
    for caps in (neg, pos):
        for t, c in ((1e-3, 4), (1e-1, 2)):
            params = {"t": t, "c": c, "interpolation": "kuhn"}
            fused = ctx.detect_zones(caps, detector=detector, t=t, c=c)
            # Each zone on its own, through the one-zone path with that zone's model and frames
            # (tofprox's detector with that zone's bin->metre map).
            alone = [bridge.detect(models[z], calibs[z], caps.zones[:, z], caps.scen.q, params,
                                   detector=detector,
                                   variant=TofproxParams(zone=z) if detector == "tofprox" else None)
                     for z in range(9)]
            d = np.stack([a["distance_m"] for a in alone], axis=1)
            any_zone = np.isfinite(d).any(axis=1)
            np.testing.assert_array_equal(fused["detected"], any_zone)
            np.testing.assert_array_equal(fused["per_zone_detected"], np.isfinite(d))
            np.testing.assert_allclose(fused["distance_m"][any_zone],
                                       np.nanmin(d[any_zone], axis=1))
            hit = np.flatnonzero(any_zone)
            np.testing.assert_allclose(d[hit, fused["zone"][hit]], fused["distance_m"][hit])
            assert (fused["zone"][~any_zone] == -1).all()
            # The fused rate is at least every zone's own rate at the same (t, c).
            assert fused["detected"].mean() >= np.isfinite(d).mean(axis=0).max()


@pytest.mark.parametrize("detector", ["paper", "tofprox"])
def test_centre_zone_of_the_fused_row_is_the_one_zone_row(ctx, detector):
    pos = ctx.captures("tpr")
    for t, c in ((1e-6, 8), (1e-3, 4)):
        fused = ctx.detect_zones(pos, detector=detector, t=t, c=c)
        one = ctx.detect(pos, ctx.model(), detector=detector, t=t, c=c)
        np.testing.assert_array_equal(fused["per_zone_detected"][:, bridge.CENTRE_ZONE], one["detected"])


def test_matched_point_of_the_fused_row_sees_robot_only_captures_only(tmp_path):
    ctx = _context(tmp_path)
    asked = []
    render = ctx._render_chunked
    ctx._render_chunked = lambda name, *a, **k: asked.append(name) or render(name, *a, **k)
    neg = ctx.captures("robot_only")
    chosen = matched_point(ctx, Row("tofprox", 9), neg)
    assert not [n for n in asked if "tpr" in n or "fov" in n or "ambient" in n], asked
    assert set(asked) >= {"robot_only", "reference_main", "calibration_main"}
    fused = ctx.detect_zones(neg, detector="tofprox", t=chosen["t"], c=chosen["c"])
    if chosen["reached"]:
        assert fused["detected"].mean() <= 0.002
    # Every zone's own FPR there is at most the fused one (it is their union).
    assert fused["per_zone_detected"].mean(axis=0).max() <= fused["detected"].mean()


def test_with_thresholds_equals_a_detector_built_at_that_point(ctx):
    neg = ctx.captures("robot_only")
    model, calib = ctx.zone_models()[1], ctx.zone_calibrations()[1]
    base = make_detector("tofprox", model, TofproxParams(base=DetectionParams(t=1e-3, c=4)), calib)
    for t, c in ((1e-6, 8), (1e-1, 2), (1e-3, 4)):
        fresh = make_detector("tofprox", model, TofproxParams(base=DetectionParams(t=t, c=c)), calib)
        a = fresh.detect(neg.zones[:, 1], neg.scen.q)
        b = base.with_thresholds(t, c).detect(neg.zones[:, 1], neg.scen.q)
        np.testing.assert_array_equal(np.asarray(a.distance_m), np.asarray(b.distance_m))


def test_zones_are_in_the_cache_key_and_one_zone_runs_have_no_fused_rows(tmp_path):
    nine = config_from_dict(TINY)
    one = config_from_dict({**TINY, "scene": {"zones": 1}})
    assert nine.digest() != one.digest()
    OutputStore(tmp_path / "o", nine.digest(), nine.data, nine.preset, resume=False)
    with pytest.raises(ConfigError, match="different configuration"):
        OutputStore(tmp_path / "o", one.digest(), one.data, one.preset, resume=True)
    ctx = _context(tmp_path, {**TINY, "scene": {"zones": 1}}, "one")
    assert [r.name for r in rows(ctx)] == ["paper", "tofprox"]
    caps = ctx.captures("robot_only")
    assert caps.zones is None
    with pytest.raises(ValueError, match="centre zone only"):
        ctx.detect_zones(caps)


def test_zones_other_than_one_or_nine_are_a_config_error():
    with pytest.raises(ConfigError, match="scene.zones"):
        config_from_dict({"scene": {"zones": 3}})


@pytest.mark.parametrize("row", [Row("paper"), Row("tofprox"), Row("paper", 9), Row("tofprox", 9)],
                         ids=lambda r: r.name)
def test_one_pass_margins_give_the_decision_at_every_point(ctx, row):
    """The matched-point search reads every (t, c) from one detection pass; it must equal
    detecting at each point."""
    from tofprox.evaluate.rows import margins, runner

    cs = [1, 2, 4, 8, 12]
    for caps in (ctx.captures("robot_only"), ctx.captures("tpr")):
        m = margins(ctx, row)(caps, cs)
        run = runner(ctx, row)
        for t in (1e-8, 1e-4, 1e-2, 3e-1):
            for k, c in enumerate(cs):
                np.testing.assert_array_equal(m[:, k] < t, run(caps, t=t, c=c)["detected"],
                                              err_msg=f"{row.name} t={t} c={c}")
