# SPDX-License-Identifier: MIT
"""The per-power-up additive bias (paper §IV-D) and its removal by the paper's calibration."""

import numpy as np
import pytest

from tofprox.sim import PowerState, SimScene, SimWorld, random_grid_q, reference_grid
from tofprox.sim.electronics import POWER_BIAS_RMS, bias_pattern
from tofprox.sim.world import HOME_Q


def _scene():
    return SimScene(SimWorld(), n_side=12)


def test_each_power_up_draws_its_own_smooth_non_negative_bias():
    a = PowerState.draw(np.random.default_rng(1))
    b = PowerState.draw(np.random.default_rng(2))
    ba, bb = a.bias(), b.bias()
    assert ba.shape == (128,) and ba.min() == 0.0 and bb.min() == 0.0
    assert np.std(ba) == pytest.approx(POWER_BIAS_RMS, abs=1e-9)
    assert np.max(np.abs(ba - bb)) > POWER_BIAS_RMS        # power-ups differ
    assert np.mean(np.abs(np.diff(ba))) < 0.3 * np.std(ba)  # correlated over bins (smooth)
    np.testing.assert_array_equal(ba, PowerState.draw(np.random.default_rng(1)).bias())
    assert not np.any(PowerState().bias())                  # the default state has none
    np.testing.assert_array_equal(bias_pattern(5, 0.0, 6.0), 0.0)


def test_calibration_at_j1_removes_the_bias_at_any_other_pose():
    # Only the bias differs between the two power-ups: h_calib = M_1 - h_ref must undo it exactly.
    a = PowerState(bias_seed=11, bias_rms=POWER_BIAS_RMS)
    b = PowerState(bias_seed=12, bias_rms=POWER_BIAS_RMS)
    scene = _scene()
    j1 = reference_grid(HOME_Q)[:1]
    q = random_grid_q(np.random.default_rng(3), 4, HOME_Q)
    m1 = scene.render_mean(j1, power=a)[0, 0]          # reference sweep's mean at J_1
    h_ref = scene.render_mean(j1, power=b)[0, 0]       # calibration frames after the power cycle
    truth = scene.render_mean(q, power=a)[:, 0]        # what the reference model expects at q
    test = scene.render_mean(q, power=b)[:, 0]
    sigma = np.sqrt(np.maximum(truth, 1.0))
    uncal = np.abs(test - truth) / sigma
    assert np.max(uncal[:, 15:81]) > 3.0               # uncalibrated: several sigma off
    np.testing.assert_allclose(test + (m1 - h_ref), truth, rtol=0, atol=1e-6)


def test_bias_scales_with_the_pulse_count_and_sits_on_zone_channels_only():
    p = PowerState(bias_seed=4, bias_rms=POWER_BIAS_RMS)
    scene = _scene()
    q = HOME_Q[None]
    full = scene.render_mean(q, channels=(0, 5), power=p) - scene.render_mean(q, channels=(0, 5))
    half = (scene.render_mean(q, channels=(5,), power=p, kilo_iterations=2000)
            - scene.render_mean(q, channels=(5,), kilo_iterations=2000))
    np.testing.assert_allclose(full[0, 1], p.bias(), atol=1e-6)
    np.testing.assert_allclose(half[0, 0], p.bias() / 2, atol=1e-6)
    np.testing.assert_allclose(full[0, 0], 0.0, atol=1e-9)


def test_cover_window_raises_the_distance_zero_peak_and_calibration_still_removes_its_change():
    from tofprox.sim.electronics import CROSSTALK_COUNTS

    q = HOME_Q[None]
    bare = SimScene(SimWorld(robot=False), n_side=8).render_mean(q, ambient="dark")[0, 0]
    cover = SimScene(SimWorld(robot=False, crosstalk="cover"), n_side=8).render_mean(q, ambient="dark")[0, 0]
    extra = (cover - bare)[:30].sum()
    assert extra == pytest.approx(CROSSTALK_COUNTS["cover"] - CROSSTALK_COUNTS["bare"], rel=0.05)
    assert np.argmax(cover) in (13, 14)
    # A new power-up changes the crosstalk scale; the change is the same at every pose.
    scene = SimScene(SimWorld(crosstalk="cover"), n_side=8)
    a, b = PowerState(crosstalk_scale=0.85), PowerState(crosstalk_scale=1.15)
    qs = np.vstack([reference_grid(HOME_Q)[:1], random_grid_q(np.random.default_rng(5), 3, HOME_Q)])
    diff = scene.render_mean(qs, power=b)[:, 0] - scene.render_mean(qs, power=a)[:, 0]
    assert np.abs(diff[0, 10:16]).max() > 1000
    np.testing.assert_allclose(diff[1:, :16], np.broadcast_to(diff[:1, :16], (3, 16)), rtol=0.02, atol=2.0)


def test_unknown_crosstalk_setup_is_refused():
    with pytest.raises(ValueError, match="bare' or 'cover"):
        SimWorld(crosstalk="glass")
