# SPDX-License-Identifier: MIT
"""The distance step on its own: peaks, bin->distance fit with cross-validation, planar real data."""

import numpy as np
import pytest

from tofprox.datasets import shared_external_dir
from tofprox.datasets.uw_json import PLANAR_SET
from tofprox.method import (BinDistanceMap, DetectionParams, cross_validate_bin_distance,
                            fit_bin_distance, peak_positions)


def test_fit_recovers_a_known_map():
    rng = np.random.default_rng(0)
    bins = rng.uniform(15, 60, 50)
    d = 0.0139 * bins - 0.17 + rng.normal(0, 1e-4, 50)
    m = fit_bin_distance(bins, d)
    assert m.slope_m_per_bin == pytest.approx(0.0139, rel=1e-3)
    assert m.intercept_m == pytest.approx(-0.17, abs=5e-3)
    rep = cross_validate_bin_distance(bins, d, k=5)
    assert len(rep.fold_mae_m) == 5 and rep.mae_m < 3e-4
    assert "5-fold CV" in str(rep)


def test_peak_positions_of_constructed_histograms():
    b = np.arange(128)
    h = 50 + 1e4 * np.exp(-0.5 * ((b - 40.3) / 1.0) ** 2)
    assert peak_positions(h)[0] == 40
    assert peak_positions(h, subbin_peak="parabolic")[0] == pytest.approx(40.3, abs=0.1)
    assert peak_positions(h, subbin_peak="spline")[0] == pytest.approx(40.3, abs=0.1)
    h[10] = 1e6                                        # before the trim range
    assert peak_positions(h)[0] == 40
    assert peak_positions(h, DetectionParams(trim=None))[0] == 10


def test_distance_map_is_configurable():
    m = BinDistanceMap(0.01, 0.1)
    assert m.distance_m(20) == pytest.approx(0.3)
    assert m.bin_index(0.3) == pytest.approx(20)
    assert BinDistanceMap().distance_m(20) == pytest.approx(0.01387 * 20 - 0.1825)


PLANAR = shared_external_dir() / PLANAR_SET


@pytest.mark.external
@pytest.mark.skipif(not PLANAR.is_file(), reason=f"real planar captures not found at {PLANAR}")
def test_planar_set_distance_step_reaches_10_mm():
    from tofprox.method._planar import planar_distance_report

    rep = planar_distance_report(PLANAR)
    assert rep["centre"]["n"] == 141                                  # 0.05-0.40 m
    assert rep["centre"]["none"]["mae_m"] <= 0.010                    # paper formula, integer peak
    assert rep["centre_all"]["none"]["mae_m"] <= 0.010                # whole set
    assert rep["centre"]["parabolic"]["mae_m"] < rep["centre"]["none"]["mae_m"]
    assert rep["held_out"]["none"]["mae_m"] < 0.005                   # fitted map, other half
    assert rep["cv"]["none"].mae_m < 0.005
