# SPDX-License-Identifier: MIT
"""Per-zone bin->metre maps of tofprox's detector: reproduced from the real planar set, each
zone's detector reads its own zone's map (from TofproxParams.zone, from the model's channel, and
in the evaluation's nine-zone fusion), and the centre zone's distance is what it was before
per-zone maps existed.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import exponnorm

from tofprox.errors import ConfigError
from tofprox.method import (PLANAR_MAP, PLANAR_MAP_GAUSSIAN, ZONE_PLANAR_MAPS, ZONE_PLANAR_MAPS_GAUSSIAN,
                            BinDistanceMap, DetectionParams, Detector, GridSpec, TofproxDetector, TofproxParams)

from one_joint import BINS, model_1d, q6
from one_joint import render_robot as render

GRID = GridSpec((5,), (0.0,), (0.2,), (9,))
PARAMS = DetectionParams(calibrate=False)
#: PLANAR_MAP_GAUSSIAN as it was before per-zone maps (commit 4364f2a): the centre zone's map
#: must not move.
CENTRE_BEFORE = BinDistanceMap(slope_m_per_bin=0.013842449, intercept_m=-0.173747626)


def test_zone_maps_reproduce_from_the_planar_set():
    from tofprox.datasets.uw_json import PLANAR_SET, shared_external_dir
    from tofprox.method import zone_map_report

    path = shared_external_dir() / PLANAR_SET
    if not path.exists():
        pytest.skip(f"the UW planar set is not at {path} (../shared/external beside the checkout)")
    report = zone_map_report(path)
    for method, table in (("none", ZONE_PLANAR_MAPS), ("gaussian", ZONE_PLANAR_MAPS_GAUSSIAN)):
        zones = report[method]["zones"]
        assert len(zones) == len(table) == 9
        for z, (entry, constant) in enumerate(zip(zones, table)):
            fit = entry["cv"]
            assert entry["n"] == 141, (method, z)
            assert fit.mapping.slope_m_per_bin == pytest.approx(constant.slope_m_per_bin, rel=1e-7), (method, z)
            assert fit.mapping.intercept_m == pytest.approx(constant.intercept_m, abs=1e-8), (method, z)
            assert abs(fit.bias_m) < 0.0005 and abs(entry["held_out"]["bias_m"]) < 0.001, (method, z)
            # Held out, a zone's own map is never worse than the centre's map read on that zone.
            assert fit.mae_m <= entry["centre_map"]["mae_m"] + 1e-4, (method, z)
        # The centre map is off by over 1 cm in some outer zone; each zone's own map is not.
        assert max(abs(e["centre_map"]["bias_m"]) for e in zones) > 0.01, method
        assert max(e["cv"].mae_m for e in zones) < 1.1 * zones[4]["cv"].mae_m, method
    gz = report["gaussian"]["zones"]
    # A per-zone slope is supported by held-out data (not only a per-zone zero): in some zone the
    # centre zone's slope with the zone's own intercept is clearly worse.
    assert max(e["shared_slope_cv"].mae_m - e["cv"].mae_m for e in gz) > 0.0005
    assert all(e["cv"].mae_m <= e["shared_slope_cv"].mae_m + 5e-5 for e in gz)


def test_centre_zone_map_is_unchanged():
    assert PLANAR_MAP_GAUSSIAN == CENTRE_BEFORE
    assert ZONE_PLANAR_MAPS_GAUSSIAN[4] is PLANAR_MAP_GAUSSIAN and ZONE_PLANAR_MAPS[4] is PLANAR_MAP
    p = TofproxParams()
    assert p.distance_map(4) == p.bin_to_distance == CENTRE_BEFORE
    assert TofproxParams(planar_map=False).distance_map(7) == DetectionParams().bin_to_distance
    assert TofproxParams(subbin_position=False).distance_map(7) is ZONE_PLANAR_MAPS[7]
    assert len(set(ZONE_PLANAR_MAPS_GAUSSIAN)) == 9                  # nine distinct maps
    with pytest.raises(ConfigError, match="zone"):
        TofproxParams(zone=9)


def bin_pulse(centre, height):
    return height * exponnorm.pdf(BINS - centre, 1.0 / 1.2, scale=1.2) / 0.25


@pytest.fixture(scope="module")
def frames():
    model = model_1d(render, GRID, PARAMS, seed=0)
    rng = np.random.default_rng(7)
    q = rng.choice(GRID.nodes()[:, 0], 60)
    H = rng.poisson(render(q) + np.stack([bin_pulse(c, 6e3) for c in rng.uniform(45, 70, 60)])).astype(float)
    return model, H, q6(q)


def positions(batch) -> np.ndarray:
    return np.array([s[0].peak_position for s in batch.segments])


def with_channel(model, channel):
    return replace(model, metadata={**model.metadata, "channel": channel})


def test_a_zone_detector_reads_its_zone_map(frames):
    model, H, q = frames
    centre = TofproxDetector(model, TofproxParams(base=PARAMS)).detect(H, q)
    assert centre.detected.all()
    pos = positions(centre)
    for z in range(9):
        by_param = TofproxDetector(model, TofproxParams(base=PARAMS, zone=z)).detect(H, q)
        by_channel = TofproxDetector(with_channel(model, z + 1), TofproxParams(base=PARAMS)).detect(H, q)
        np.testing.assert_array_equal(positions(by_param), pos)      # only the map differs
        np.testing.assert_allclose(by_param.distance_m, ZONE_PLANAR_MAPS_GAUSSIAN[z].distance_m(pos), rtol=1e-12)
        np.testing.assert_array_equal(by_channel.distance_m, by_param.distance_m)
        single = TofproxDetector(with_channel(model, z + 1), TofproxParams(base=PARAMS)).detect(H[0], q[0])
        assert single.distance_m == pytest.approx(by_param.distance_m[0], abs=1e-9)
    # Zones 7 and 8 see a plane's return ~1.5 cm later than the centre zone does (planar set): the
    # same histogram read in zone 7 is a nearer object.
    z7 = TofproxDetector(model, TofproxParams(base=PARAMS, zone=7)).detect(H, q)
    assert (z7.distance_m < centre.distance_m - 0.005).all()
    # The zone's own map also survives re-thresholding.
    det = TofproxDetector(with_channel(model, 9), TofproxParams(base=PARAMS))   # channel 9 = zone 8
    np.testing.assert_allclose(det.with_thresholds(PARAMS.t, PARAMS.c).detect(H, q).distance_m,
                               ZONE_PLANAR_MAPS_GAUSSIAN[8].distance_m(pos), rtol=1e-12)
    with pytest.raises(ConfigError, match="channel 0"):
        TofproxDetector(with_channel(model, 0), TofproxParams(base=PARAMS))


def test_centre_zone_distance_is_unchanged(frames):
    model, H, q = frames
    plain = TofproxDetector(model, TofproxParams(base=PARAMS)).detect(H, q)
    ch5 = TofproxDetector(with_channel(model, 5), TofproxParams(base=PARAMS)).detect(H, q)
    np.testing.assert_array_equal(ch5.distance_m, plain.distance_m)
    np.testing.assert_allclose(plain.distance_m, CENTRE_BEFORE.distance_m(positions(plain)), rtol=1e-12)
    # The paper's method has one map (the paper's) whatever the zone.
    paper = Detector(model, PARAMS).detect(H, q)
    paper8 = Detector(with_channel(model, 8), PARAMS).detect(H, q)
    np.testing.assert_array_equal(paper8.distance_m, paper.distance_m)


def test_evaluation_fusion_reads_each_zones_map(frames):
    from tofprox.evaluate import bridge

    model, H, q = frames
    zones = np.repeat(H[:, None, :], 9, axis=1)                      # the same return in every zone
    models = {z: model for z in range(9)}
    fused = bridge.detect_zones(models, {z: None for z in range(9)}, zones, q, {"calibrate": False},
                                detector="tofprox")
    pos = positions(TofproxDetector(model, TofproxParams(base=PARAMS)).detect(H, q))
    per_zone = np.stack([m.distance_m(pos) for m in ZONE_PLANAR_MAPS_GAUSSIAN], axis=1)
    np.testing.assert_allclose(fused["distance_m"], per_zone.min(axis=1), rtol=1e-12)
    np.testing.assert_array_equal(fused["zone"], per_zone.argmin(axis=1))
    paper = bridge.detect_zones(models, {z: None for z in range(9)}, zones, q, {"calibrate": False})
    np.testing.assert_array_equal(paper["zone"], np.zeros(len(q), dtype=int))   # one map: a tie, zone 0


def test_a_saved_zone_model_keeps_its_zone(frames, tmp_path):
    from tofprox.method import ReferenceModel

    model, H, q = frames
    path = with_channel(model, 8).save(tmp_path / "zone7.npz")     # channel 8 = zone 7
    det = TofproxDetector(ReferenceModel.load(path), TofproxParams(base=PARAMS))
    assert det.zone == 7
    pos = positions(det.detect(H, q))
    np.testing.assert_allclose(det.detect(H, q).distance_m, ZONE_PLANAR_MAPS_GAUSSIAN[7].distance_m(pos),
                               rtol=1e-12)
