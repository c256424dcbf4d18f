# SPDX-License-Identifier: MIT
"""tofprox's distance step: the sub-bin position of a return inside its segment, the planar maps
fitted with each position estimator (reproduced from the real planar set), the map selection, and
the paper's method keeping its integer peak.

Truth by construction: pulses are built by sampling continuous shapes (not the estimator's
Gaussian: a hyperbolic-secant pulse and exponentially modified Gaussians with a tail) at a known
centre, so a shift of the shape by d bins must move the estimate by d.
"""

import numpy as np
import pytest
from scipy.stats import exponnorm

from tofprox.errors import ConfigError
from tofprox.method import (FEATURES, PLANAR_MAP, PLANAR_MAP_GAUSSIAN, BinDistanceMap, DetectionParams,
                            Detector, GridSpec, TofproxDetector, TofproxParams, ablation_variants,
                            make_detector, peak_positions)
from tofprox.method._excess import gaussian_offset, subbin_position
from tofprox.method._peaks import gaussian_offsets

from one_joint import BINS, assert_same_segments, model_1d, q6
from one_joint import render_robot as render

GRID = GridSpec((5,), (0.0,), (0.2,), (9,))
PARAMS = DetectionParams(calibrate=False)

#: Continuous pulse shapes f(x - centre) of a few bins' width, none of them a Gaussian.
SHAPES = {
    "sech² (1 bin)": lambda x: 1.0 / np.cosh(x) ** 2,
    "sech² (2 bins)": lambda x: 1.0 / np.cosh(x / 2.0) ** 2,
    "ex-Gaussian σ 1, τ 1": lambda x: exponnorm.pdf(x, 1.0, scale=1.0),
    "ex-Gaussian σ 1.2, τ 2": lambda x: exponnorm.pdf(x, 2.0 / 1.2, scale=1.2),
}


def sampled(shape, centre: float, n: int = 40) -> np.ndarray:
    return shape(np.arange(n, dtype=float) - centre)


@pytest.mark.parametrize("name", list(SHAPES))
def test_subbin_position_follows_a_known_fractional_shift(name):
    shape = SHAPES[name]
    ref = sampled(shape, 20.0)
    p0 = subbin_position(ref, int(np.argmax(ref)))
    for d in np.linspace(-0.5, 0.5, 21):
        y = sampled(shape, 20.0 + d)
        k = int(np.argmax(y))
        # The integer peak is off by up to half a bin (or more, for a tailed pulse); the
        # estimate follows the shift to a few hundredths of a bin.
        assert subbin_position(y, k) - p0 == pytest.approx(d, abs=0.05), (name, d)
        assert subbin_position(list(y), k) == subbin_position(y, k)      # lists and arrays alike


def test_subbin_position_beats_the_integer_peak_under_poisson_noise():
    rng = np.random.default_rng(1)
    shape = SHAPES["ex-Gaussian σ 1, τ 1"]
    ref = sampled(shape, 20.0)
    offset = subbin_position(ref, int(np.argmax(ref))) - 20.0      # the shape's own peak offset
    centres = rng.uniform(15.0, 25.0, 2000)
    err_sub, err_int = [], []
    for c in centres:
        y = rng.poisson(3000.0 * sampled(shape, c) + 50.0) - 50.0   # counts above a known DC
        k = int(np.argmax(y))
        err_sub.append(subbin_position(y, k) - offset - c)
        err_int.append(k - round(offset) - c)
    mae_sub, mae_int = np.abs(err_sub).mean(), np.abs(err_int).mean()
    assert mae_int > 0.2 and mae_sub < 0.5 * mae_int, (mae_sub, mae_int)
    assert abs(np.mean(err_sub)) < 0.03


def test_subbin_position_edges_and_fallbacks():
    assert subbin_position([5.0, 1.0, 0.5], 0) == 0.0                 # no left neighbour
    assert subbin_position([0.5, 1.0, 5.0], 2) == 2.0                 # no right neighbour
    assert subbin_position([1.0, 1.0, 1.0], 1) == 1.0                 # flat top: no vertex
    # A neighbour <= 0 (a shadow beside the return): the parabola through the values, which for
    # (-1, 2, 1) has its vertex a quarter bin to the right; never beyond half a bin.
    assert subbin_position([-1.0, 2.0, 1.0], 1) == pytest.approx(1.25)
    assert subbin_position([-9.0, 1.0, 1.0], 1) <= 1.5


def test_batch_and_scalar_gaussian_offsets_agree():
    rng = np.random.default_rng(2)
    y = rng.normal(0.5, 1.0, (5000, 3))
    y[::7, 1] = y[::7, 0]                                              # flat tops
    y[::11, 0] = 0.0                                                   # a zero neighbour
    y[::13] = np.abs(y[::13]) + 1e-3                                   # all positive
    batch = gaussian_offsets(y[:, 0], y[:, 1], y[:, 2])
    scalar = [gaussian_offset(*row) for row in y.tolist()]
    np.testing.assert_allclose(batch, scalar, rtol=0, atol=1e-12)
    assert np.abs(batch).max() <= 0.5


# ---------------------------------------------------------------- in the detector


def bin_pulse(centre, height):
    """A tailed return (ex-Gaussian σ 1.2 bin, τ 1 bin) whose highest point is near ``centre``."""
    return height * exponnorm.pdf(BINS - centre, 1.0 / 1.2, scale=1.2) / 0.25



@pytest.fixture(scope="module")
def model():
    return model_1d(render, GRID, PARAMS, seed=0)


def test_detector_position_follows_an_object_between_bins(model):
    rng = np.random.default_rng(3)
    n = 300
    q = rng.choice(GRID.nodes()[:, 0], n)
    centres = rng.uniform(55.0, 65.0, n)
    H = rng.poisson(render(q) + np.stack([bin_pulse(c, 6e3) for c in centres])).astype(float)
    ref = bin_pulse(60.0, 1.0)
    shape_offset = subbin_position(ref, int(np.argmax(ref))) - 60.0
    sub = TofproxDetector(model, TofproxParams(base=PARAMS)).detect(H, q6(q))
    whole = TofproxDetector(model, TofproxParams(base=PARAMS, subbin_position=False)).detect(H, q6(q))
    assert sub.detected.all() and whole.detected.all()
    pos = np.array([s[0].peak_position for s in sub.segments])
    ipos = np.array([s[0].peak_position for s in whole.segments])
    assert np.array_equal(ipos, np.round(ipos))                     # the switch off: integer peaks
    err_sub, err_int = pos - shape_offset - centres, ipos - shape_offset - centres
    assert np.abs(err_sub).mean() < 0.1 < np.abs(err_int).mean(), (np.abs(err_sub).mean(), np.abs(err_int).mean())
    # Each estimator reads its own planar map.
    np.testing.assert_allclose(sub.distance_m, PLANAR_MAP_GAUSSIAN.distance_m(pos))
    np.testing.assert_allclose(whole.distance_m, PLANAR_MAP.distance_m(ipos))
    det = TofproxDetector(model, TofproxParams(base=PARAMS))
    for i in range(0, n, 37):                                        # the one-frame path agrees
        assert_same_segments(det.detect(H[i], q6(q)[i]).segments, sub.segments[i])


def test_papers_method_keeps_the_integer_peak(model):
    rng = np.random.default_rng(5)
    q = rng.choice(GRID.nodes()[:, 0], 100)
    H = rng.poisson(render(q) + bin_pulse(60.3, 6e3)[None]).astype(float)
    paper = Detector(model, PARAMS).detect(H, q6(q))
    assert paper.detected.all()
    for segs, dist in zip(paper.segments, paper.distance_m):
        assert segs[0].peak_position == segs[0].peak_bin
        assert dist == pytest.approx(BinDistanceMap().distance_m(segs[0].peak_bin))
    # make_detector("paper", ...) with tofprox's settings is still the paper's detector.
    assert isinstance(make_detector("paper", model, TofproxParams(base=PARAMS)), Detector)
    again = make_detector("paper", model, TofproxParams(base=PARAMS)).detect(H, q6(q))
    np.testing.assert_array_equal(again.distance_m, paper.distance_m)


# ---------------------------------------------------------------- maps and selection


def test_map_selection_follows_the_estimator(model):
    assert TofproxParams().bin_to_distance == PLANAR_MAP_GAUSSIAN
    assert TofproxParams(subbin_position=False).bin_to_distance == PLANAR_MAP
    assert TofproxParams(planar_map=False).bin_to_distance == DetectionParams().bin_to_distance
    assert TofproxParams().peak_method == "gaussian"
    assert TofproxParams(subbin_position=False).peak_method == "none"
    assert TofproxParams.only("planar_map").bin_to_distance == PLANAR_MAP
    assert isinstance(make_detector("tofprox", model, PARAMS), TofproxDetector)
    with pytest.raises(ConfigError, match="unknown detector"):
        make_detector("best", model, PARAMS)
    variants = ablation_variants(PARAMS)
    assert set(variants) == {"none", "all"} | {f"{f} only" for f in FEATURES}
    assert "subbin_position only" in variants
    assert variants["all"].features_on() == FEATURES and variants["none"].features_on() == ()
    with pytest.raises(ConfigError):
        TofproxParams.only("magic")
    with pytest.raises(ConfigError):
        TofproxParams(k_of_n=(3, 2))
    with pytest.raises(ConfigError):
        DetectionParams(subbin_peak="quadratic")


def test_gaussian_peak_positions_of_a_constructed_histogram():
    h = 50.0 + 1e4 * SHAPES["sech² (1 bin)"](BINS - 40.3)
    assert peak_positions(h)[0] == 40
    assert peak_positions(h, subbin_peak="gaussian")[0] == pytest.approx(40.3, abs=0.03)


def test_planar_maps_reproduce_from_the_planar_set():
    from tofprox.datasets.uw_json import PLANAR_SET, shared_external_dir
    from tofprox.method import planar_distance_report

    path = shared_external_dir() / PLANAR_SET
    if not path.exists():
        pytest.skip(f"the UW planar set is not at {path} (../shared/external beside the checkout)")
    cv = planar_distance_report(path)["cv"]
    for method, constant in (("none", PLANAR_MAP), ("gaussian", PLANAR_MAP_GAUSSIAN)):
        fit = cv[method]
        assert fit.mapping.slope_m_per_bin == pytest.approx(constant.slope_m_per_bin, rel=1e-7), method
        assert fit.mapping.intercept_m == pytest.approx(constant.intercept_m, abs=1e-8), method
        assert abs(fit.bias_m) < 0.001, method                       # held-out folds, not the fit
    assert cv["none"].mae_m < 0.005
    # The sub-bin position with its own map: under a third of the integer peak's held-out error.
    assert cv["gaussian"].mae_m < 0.35 * cv["none"].mae_m
    assert cv["gaussian"].fold_mae_m.max() < cv["none"].fold_mae_m.min()
