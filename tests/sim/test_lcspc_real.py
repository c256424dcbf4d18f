# SPDX-License-Identifier: MIT
"""Pulse shape and reference channel against the real LCSPCData captures (sensor-model.md §5)."""

import numpy as np
import pytest

from tofprox.datasets import load_uw_json, shared_external_dir
from tofprox.sim.electronics import reference_counts
from tofprox.sim.pulse import ZONE_IRF, kernel_matrix

ROOT = shared_external_dir() / "LCSPCData" / "real"
FILES = ["bust/bust.json", "pyramid/pyramid.json", "tall_block/tall_block.json"]
# Skip only when the shared folder is absent; a missing file inside it is a failure, not a skip.
pytestmark = pytest.mark.skipif(not shared_external_dir().is_dir(),
                                reason=f"real captures not available: {shared_external_dir()} is absent "
                                "(needs ../shared/external beside the checkout)")


@pytest.fixture(scope="module")
def lcspc():
    caps = [load_uw_json(ROOT / f) for f in FILES]
    zones = np.concatenate([c.zones.reshape(-1, 128) for c in caps]).astype(float)
    ref = np.concatenate([c.reference for c in caps]).astype(float)
    return zones, ref


def _fwhm(h):
    i = int(np.argmax(h))
    half = h[i] / 2
    lo, hi = i, i
    while h[lo] > half:
        lo -= 1
    while h[hi] > half:
        hi += 1
    return (hi - 1 + (h[hi - 1] - half) / (h[hi - 1] - h[hi])) - (lo + (half - h[lo]) / (h[lo + 1] - h[lo]))


def test_reference_channel_matches_the_real_one(lcspc):
    _, ref = lcspc
    real = ref.mean(0)
    sim = reference_counts()
    assert np.argmax(sim) == np.argmax(real) == 14
    assert sim.max() == pytest.approx(real.max(), rel=0.1)
    assert sim[:10].mean() == pytest.approx(real[:10].mean(), abs=3)
    # Shape around the peak: within 0.1 of the peak-normalised real mean at bins 12..20.
    assert np.abs(sim[12:21] / sim.max() - real[12:21] / real.max()).max() < 0.1


def test_zone_pulse_shape_matches_narrow_real_returns(lcspc):
    zones, _ = lcspc
    sig = zones - np.median(zones[:, :10], axis=1, keepdims=True)
    peaks = sig.argmax(1)
    keep = [(h, p) for h, p in zip(sig, peaks) if 18 <= p <= 60 and h[p] > 5e3]
    narrow = [h[p - 2:p + 9] / h[p] for h, p in keep if _fwhm(h) < 2.75]
    assert len(narrow) > 100
    real = np.median(narrow, axis=0)
    k = kernel_matrix(ZONE_IRF, 0.0)
    rows = [k[j] for j in range(30 * 8, 31 * 8)]  # every sub-bin phase
    sim = np.median([r[np.argmax(r) - 2:np.argmax(r) + 9] / r.max() for r in rows], axis=0)
    print("\nreal:", np.round(real, 3), "\nsim: ", np.round(sim, 3))
    assert np.abs(sim - real).max() < 0.15
    assert np.abs(sim[5:] - real[5:]).max() < 0.05  # the exponential tails (offsets ≥ +3)
