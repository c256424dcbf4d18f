# SPDX-License-Identifier: MIT
"""The forward model against real TMF8820 captures of a fronto-parallel plane (sensor-model.md §12).

Data: SPAD-ICCP-Summer-School distance_data.json (159 frames, plane at 0.005–0.40 m, centre
zone = channel 5 of SPAD map 1, Ω ≈ 0.032 sr). Two parameters are fitted on this data set,
both in the test and both reported: the ambient level A (from the far pre-peak DC) and one
time shift δ (the data set's distance reference point; the power-up shift of §6.4).
"""

import numpy as np
import pytest

from tofprox.datasets import load_uw_json, shared_external_dir
from tofprox.datasets.uw_json import PLANAR_SET
from tofprox.sim import HOME_Q, PowerState, SimScene, SimWorld, planar_target
from tofprox.sim.electronics import REFERENCE_PULSES

PATH = shared_external_dir() / PLANAR_SET
# Skip only when the shared folder is absent; a missing file inside it is a failure, not a skip.
pytestmark = pytest.mark.skipif(not shared_external_dir().is_dir(),
                                reason=f"real captures not available: {shared_external_dir()} is absent "
                                "(needs ../shared/external beside the checkout)")


def subpeak(h):
    """Peak position with a 3-point parabola on log counts (same estimator for real and sim)."""
    i = int(np.argmax(h))
    a, b, c = np.log(np.maximum(h[i - 1:i + 2], 1.0))
    return i + 0.5 * (a - c) / (a - 2 * b + c)


def fwhm(h):
    """Full width at half maximum (bins) above the pre-peak DC, linear interpolation."""
    h = h - np.median(h[:10])
    i = int(np.argmax(h))
    half = h[i] / 2
    lo = i
    while h[lo] > half:
        lo -= 1
    hi = i
    while h[hi] > half:
        hi += 1
    return (hi - 1 + (h[hi - 1] - half) / (h[hi - 1] - h[hi])) - (lo + (half - h[lo]) / (h[lo + 1] - h[lo]))


@pytest.fixture(scope="module")
def planar():
    real = load_uw_json(PATH)
    d = real.ground_truth_m
    z = real.zones[:, 4].astype(float)
    scene = SimScene(SimWorld(robot=False), zones="map1", n_side=16)
    q = np.tile(HOME_Q, (len(d), 1))
    rows = [planar_target(float(x)) for x in d]
    sim1 = scene.render_mean_rows(q, rows, channels=(5,), ambient=1.0)[:, 0]
    far = d >= 0.3
    level = float(np.median(z[far, :10].mean(1) / sim1[far, :10].mean(1)))
    mid = (d >= 0.05) & (d <= 0.40)
    delta = float(np.mean([subpeak(r) - subpeak(s) for r, s in zip(z[mid], sim1[mid])]))
    sim = scene.render_mean_rows(q, rows, channels=(5,), ambient=level, power=PowerState(shift=delta))[:, 0]
    print(f"\nfitted on the planar set: ambient A = {level:.3f}, time shift δ = {delta:+.3f} bin")
    return d, z, sim, level, delta


def test_fitted_parameters_are_plausible(planar):
    _, _, _, level, delta = planar
    assert 0.3 < level < 3.0          # an indoor lab, A ≈ 1
    assert -1.0 < delta < 0.0         # the data's peaks sit ≈0.5–0.7 bin before b(d) (§5.1)


def test_peak_positions_within_0p7_bin(planar):
    d, z, sim, _, _ = planar
    sel = (d >= 0.05) & (d <= 0.40)
    err = np.array([subpeak(r) - subpeak(s) for r, s in zip(z[sel], sim[sel])])
    print(f"peak error: max |Δ| = {np.abs(err).max():.2f} bin, RMS {np.sqrt(np.mean(err ** 2)):.2f}")
    assert np.abs(err).max() <= 0.7
    # δ only removes a constant offset; the bins-per-metre slope is not fitted and must agree
    # with the data's (the doc's 72.07 bin/m formula is itself within ≈1 % of the data).
    slope_sim = np.polyfit(d[sel], [subpeak(h) for h in sim[sel]], 1)[0]
    slope_real = np.polyfit(d[sel], [subpeak(h) for h in z[sel]], 1)[0]
    print(f"peak slope: sim {slope_sim:.2f}, real {slope_real:.2f} bin/m")
    assert slope_sim == pytest.approx(slope_real, rel=0.015)


def test_fwhm_beyond_10cm(planar):
    d, z, sim, _, _ = planar
    sel = (d > 0.10) & (d <= 0.40)
    w_sim = np.array([fwhm(h) for h in sim[sel]])
    w_real = np.array([fwhm(h) for h in z[sel]])
    print(f"FWHM sim {w_sim.min():.2f}–{w_sim.max():.2f}, real {w_real.min():.2f}–{w_real.max():.2f} bins")
    assert np.all((w_sim > 2.1) & (w_sim < 2.8))
    assert abs(np.median(w_sim) - np.median(w_real)) < 0.15



@pytest.mark.xfail(strict=True, reason=(
    "product gap, issue 4 (FWHM 2.4-2.8 bins beyond 10 cm): the simulated pulse does not broaden "
    "with distance as the real one does; with this estimator sim stays at 2.17-2.39 bins while real "
    "grows to 2.5-2.76 at 0.3-0.4 m (capture-by-capture gap up to 0.3 bin). Remove the marker when fixed."))
def test_fwhm_follows_the_real_captures_beyond_10cm(planar):
    d, z, sim, _, _ = planar
    sel = (d > 0.10) & (d <= 0.40)
    gap = np.array([fwhm(s) - fwhm(r) for s, r in zip(sim[sel], z[sel])])
    print(f"FWHM sim − real per capture: {gap.min():+.2f} … {gap.max():+.2f} bins")
    # Compared with the real captures, not with the 2.4-2.8 band directly: with this
    # estimator the real captures themselves measure 2.24-2.76 bins.
    assert np.abs(gap).max() < 0.15

def test_total_counts_within_factor_2(planar):
    d, z, sim, _, _ = planar
    sel = d >= 0.03
    tot_real = (z[sel] - z[sel, :10].mean(1, keepdims=True)).sum(1)
    tot_sim = (sim[sel] - sim[sel, :10].mean(1, keepdims=True)).sum(1)
    ratio = tot_sim / tot_real
    print(f"total counts sim/real: {ratio.min():.2f}–{ratio.max():.2f}")
    assert np.all((ratio > 0.5) & (ratio < 2.0))


def test_dc_bins_are_poisson(planar):
    d, z, sim, _, _ = planar
    rng = np.random.default_rng(0)
    sel = d >= 0.2
    frames = SimScene.sample(sim[sel], 20, rng).astype(float)[..., :10]
    ratio_sim = np.median(frames.var(-1, ddof=1) / frames.mean(-1))
    ratio_real = np.median(z[sel, :10].var(-1, ddof=1) / z[sel, :10].mean(-1))
    print(f"DC var/mean: sim {ratio_sim:.2f}, real {ratio_real:.2f}")
    assert 0.85 < ratio_sim < 1.15 and abs(ratio_sim - ratio_real) < 0.25


def test_pile_up_drop_of_dc_after_a_strong_return(planar):
    d, z, sim, _, _ = planar
    sel = (d >= 0.1) & (d <= 0.40)
    ratio_real = z[sel, 100:].mean(1) / z[sel, :10].mean(1)
    ratio_sim = sim[sel, 100:].mean(1) / sim[sel, :10].mean(1)
    s = (sim[sel] - sim[sel, :10].mean(1, keepdims=True)).sum(1) / REFERENCE_PULSES
    print(f"post/pre DC: max |sim − real| = {np.abs(ratio_sim - ratio_real).max():.2f}")
    assert np.abs(ratio_sim - ratio_real).max() < 0.15
    # The drop grows with the signal (pile-up), as in the data.
    assert np.corrcoef(s, ratio_sim)[0, 1] < -0.9
    assert ratio_sim.min() < 0.7


def test_near_range_loss_below_2p5cm(planar):
    d, z, sim, _, _ = planar

    def normalised(h):
        s = np.clip((h - h[:, :10].mean(1, keepdims=True)).sum(1) / REFERENCE_PULSES, 0, 0.99)
        return -np.log1p(-s) * d ** 2

    for name, h in (("sim", sim), ("real", z)):
        n = normalised(h)
        far = n[(d >= 0.3) & (d <= 0.4)].mean()
        near = n[(d >= 0.01) & (d <= 0.025)] / far
        print(f"{name}: near-range signal ≤ {near.max():.4f} of far range")
        assert near.max() < 0.01


def test_all_nine_zones_within_factor_1p5_at_far_range():
    real = load_uw_json(PATH)
    d = real.ground_truth_m
    sel = np.nonzero((d >= 0.3) & (d <= 0.4))[0][::3]
    scene = SimScene(SimWorld(robot=False), zones="map1", n_side=16)
    q = np.tile(HOME_Q, (len(sel), 1))
    sim = scene.render_mean_rows(q, [planar_target(float(d[i])) for i in sel], channels=range(1, 10),
                                 ambient=0)
    tot_sim = sim.sum(-1).mean(0)
    z = real.zones[sel].astype(float)
    tot_real = (z - z[..., :10].mean(-1, keepdims=True)).sum(-1).mean(0)
    ratio = tot_sim / tot_real
    print(f"\nper-zone total sim/real at 0.30–0.40 m: {np.round(ratio, 2)}")
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5))
