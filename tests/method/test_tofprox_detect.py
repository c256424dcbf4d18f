# SPDX-License-Identifier: MIT
"""tofprox detector: features 2 (distance from the excess) and 3 (ambient), and agreement with
the paper's method when every feature is off (the distance's sub-bin position, planar maps and
the selection API: test_tofprox_distance.py).

Truth by construction: frames are rendered from a robot return at a known bin plus objects at
known bins (and a known ambient level), so the right answer is the rendered object's bin.
"""

import numpy as np
import pytest

from tofprox.method import DetectionParams, Detector, GridSpec, TofproxDetector, TofproxParams, make_detector
from tofprox.method._excess import split_run, z_threshold

from one_joint import BINS, assert_same_segments, model_1d, q6
from one_joint import render_robot as render

GRID = GridSpec((5,), (0.0,), (0.2,), (9,))
PARAMS = DetectionParams(calibrate=False)


def pulse(centre, height):
    return height * np.exp(-0.5 * ((BINS - centre) / 1.2) ** 2)



@pytest.fixture(scope="module")
def model():
    return model_1d(render, GRID, PARAMS, seed=0)



def test_every_feature_off_is_the_paper_method(small_model, robot_mean):
    rng = np.random.default_rng(2)
    g = small_model.grid
    lo, hi = np.array(g.start), np.array(g.stop)
    q = np.zeros((800, 6))
    q[:, 3:] = lo + (hi - lo) * rng.random((800, 3))
    mean = robot_mean(q[:, 3:])
    mean[::3] += pulse(rng.uniform(35, 70, 1)[0], 2e4)
    H = rng.poisson(mean).astype(float)
    paper = Detector(small_model, PARAMS).detect(H, q)
    ours = TofproxDetector(small_model, TofproxParams.none(PARAMS)).detect(H, q)
    assert np.array_equal(np.isnan(paper.distance_m), np.isnan(ours.distance_m))
    assert 0.2 < paper.detected.mean() < 0.9
    np.testing.assert_allclose(ours.distance_m, paper.distance_m, equal_nan=True)
    np.testing.assert_allclose(ours.p, paper.p, rtol=1e-9, atol=1e-12)
    one = TofproxDetector(small_model, TofproxParams.none(PARAMS)).detect(H[3], q[3])
    assert one.distance_m == (None if np.isnan(paper.distance_m[3]) else pytest.approx(paper.distance_m[3]))


def test_finger_in_front_of_the_shadowed_wrist_is_found_by_the_excess(model):
    # The robot's return at bin 40 is half shadowed by a finger whose return (weaker than what
    # is left of the robot's) sits at bin 37: one flagged run spans both.
    q = np.full(200, 0.0)
    counts = render(q)
    counts += pulse(37.0, 6e3)[None] - 0.5 * pulse(40.0, 3e4)[None]
    H = np.random.default_rng(4).poisson(counts).astype(float)
    base = DetectionParams(calibrate=False)
    paper = make_detector("paper", model, base).detect(H, q6(q))
    det = make_detector("tofprox", model, TofproxParams.only("excess_peak", base))
    ours = det.detect(H, q6(q))
    finger_m = base.bin_to_distance.distance_m(37.0)
    for i in range(0, 200, 40):
        assert det.detect(H[i], q6(q)[i]).segments == ours.segments[i]
    assert paper.detected.all() and ours.detected.all()
    assert np.median(np.abs(paper.distance_m - finger_m)) > 0.02          # the paper picks the wrist
    assert np.abs(ours.distance_m - finger_m).max() <= base.bin_to_distance.slope_m_per_bin + 1e-9


def test_two_objects_in_one_run_are_split_and_the_nearer_reported(model):
    q = np.full(200, 0.0)
    counts = render(q) + pulse(52.0, 5e3)[None] + pulse(57.0, 2e4)[None]    # nearer one weaker
    H = np.random.default_rng(6).poisson(counts).astype(float)
    base = DetectionParams(calibrate=False)
    paper = Detector(model, base).detect(H, q6(q))
    det = TofproxDetector(model, TofproxParams.only("excess_peak", base))
    ours = det.detect(H, q6(q))
    near_m = base.bin_to_distance.distance_m(52.0)
    for i in range(0, 200, 40):                  # the single-frame path splits the same way
        assert det.detect(H[i], q6(q)[i]).segments == ours.segments[i]
    assert np.median(np.abs(paper.distance_m - near_m)) > 0.05
    assert np.abs(ours.distance_m - near_m).max() <= base.bin_to_distance.slope_m_per_bin + 1e-9
    assert all(len(s) == 2 for s in ours.segments)


def test_split_run_rules():
    z = z_threshold(0.001)
    assert abs(np.exp(-z * z / 2) - 0.001) < 1e-12
    s = [0.01] * 7
    # sign change: the shadow (negative excess) is not an object; the positive part's peak is.
    assert split_run([0.5, 0.9, 0.4, -0.3, -0.8, -0.2, -0.1], [1] * 7, s, z) == ([(0, 2, 1)], True)
    # a dip far below both maxima splits; a dip within noise does not.
    assert split_run([0.5, 0.9, 0.1, 0.8, 0.4], [1] * 5, [0.01] * 5, z) == ([(0, 2, 1), (3, 4, 3)], True)
    assert split_run([0.5, 0.9, 0.88, 0.89, 0.4], [1] * 5, [0.01] * 5, z) == ([(0, 4, 1)], True)
    # only a shadow: the paper's rule (peak of h)
    assert split_run([-0.5, -0.9, -0.2, -0.1], [3, 1, 7, 2], [0.01] * 4, z) == ([(0, 3, 2)], False)


def test_high_ambient_keeps_fpr_low_and_objects_detected(model):
    rng = np.random.default_rng(8)
    q = rng.choice(GRID.nodes()[:, 0], 1500)
    H = rng.poisson(render(q, dc=3000.0)).astype(float)                     # 30x the reference's
    Ho = H + rng.poisson(np.broadcast_to(pulse(60.0, 8e3), H.shape))
    amb = TofproxParams(base=PARAMS, displacement=False, interpolation_variance=False,
                        excess_peak=False, planar_map=False)
    fpr, tpr = {}, {}
    for name, det in (("paper", Detector(model, PARAMS)), ("ambient", TofproxDetector(model, amb))):
        fpr[name] = float(det.detect(H, q6(q)).detected.mean())
        tpr[name] = float(det.detect(Ho, q6(q)).detected.mean())
    assert fpr["paper"] > 0.3 and fpr["ambient"] < 0.01, fpr
    assert tpr["ambient"] > 0.99, tpr
    # Each ambient feature alone helps; neither is enough on its own at 30x.
    for f in ("ambient_variance", "ambient_normalisation"):
        alone = TofproxDetector(model, TofproxParams.only(f, PARAMS)).detect(H, q6(q)).detected.mean()
        assert alone < fpr["paper"]


def test_single_frame_equals_batch_row(model):
    rng = np.random.default_rng(9)
    q = rng.uniform(0, GRID.stop[0], 50)
    H = rng.poisson(render(q) + pulse(60.0, 4e3)[None]).astype(float)
    det = TofproxDetector(model, TofproxParams(base=PARAMS))
    batch = det.detect(H, q6(q))
    for i in range(0, 50, 7):
        one = det.detect(H[i], q6(q)[i])
        assert_same_segments(one.segments, batch.segments[i])
        p_l, _, inside = det.likelihood(H[i:i + 1], q6(q)[i:i + 1])
        assert inside.all()
        np.testing.assert_allclose(p_l[0], batch.p[i], rtol=1e-6, atol=1e-12)
        # The one-frame and batch KDE searches agree to ~1e-7 counts (tests/method/test_kde_*).
        np.testing.assert_allclose(one.p, batch.p[i], atol=1e-4)
