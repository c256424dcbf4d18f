# SPDX-License-Identifier: MIT
"""Both exact KDE-mode searches (one frame: kde_mode_1d; batched: kde_mode_sorted) on adversarial
windows against a dense brute-force search: all-zero, flat, ties, single values, huge offsets,
negative counts, spreads far beyond the cached grid."""

import numpy as np
import pytest

from tofprox.method import kde_density
from tofprox.method._kde_batch import kde_mode_sorted
from tofprox.method._kde_single import kde_mode_1d

import kde_cases

SIGMA = kde_cases.SIGMA


def _near_values_brute_force(h, sigma=SIGMA):
    """Dense search near every value (the maximiser lies within σ·sqrt(2 ln n) < 4σ of one, as
    f(x) >= f(h_i) >= 1 there): 0.01 count over h_i ± 4σ, then 1e-5 around the 5 best."""
    h = np.sort(np.asarray(h, dtype=np.float64))
    xs = np.unique(np.round((h[:, None] + np.arange(-4 * sigma, 4 * sigma, 0.01)[None]).ravel(), 2))
    f = np.concatenate([kde_density(xs[i:i + 4096], h, sigma) for i in range(0, xs.size, 4096)])
    best = -np.inf
    for x0 in xs[np.argsort(f)[-5:]]:
        best = max(best, kde_density(np.arange(x0 - 0.01, x0 + 0.01, 1e-5), h, sigma).max())
    return best


def _windows():
    rng = np.random.default_rng(31)
    wide = np.linspace(0, 1e5, 80)
    wide[[10, 11]] = wide[50] + np.array([0.5, 1.5])
    cases = {
        "all zero": np.zeros(80),
        "flat (all equal)": np.full(80, 120.0),
        "one value": np.array([7.25]),
        "two values 2σ apart (flat top)": np.array([0.0, 10.0]),
        "exact tie of two clusters": np.array([10.0] * 40 + [60.0] * 40),
        "tie of two clusters 3σ apart": np.array([100.0] * 30 + [115.0] * 30),
        "uniform spread (flat density)": np.linspace(100.0, 300.0, 80),
        "integer Poisson ambient": rng.poisson(120, 80).astype(float),
        "huge offset": 1e9 + rng.poisson(120, 80),
        "negative counts (calibrated)": rng.normal(-40.0, 6.0, 80),
        "one cluster in a 1e5 spread": wide,
        "isolated values 1e4 apart": np.arange(80) * 1e4,
        "mostly peaks, few ambient bins": np.concatenate([rng.uniform(1e3, 6e4, 70), rng.poisson(120, 10)]),
    }
    for i, h in enumerate(kde_cases.mixtures(rng, 6)):
        cases[f"random mixture {i}"] = h
    return cases


CASES = _windows()


@pytest.mark.parametrize("name", list(CASES))
def test_both_searches_reach_the_brute_force_maximum(name):
    h = CASES[name]
    f_ref = _near_values_brute_force(h)
    one = kde_mode_1d(h, SIGMA)
    many = kde_mode_sorted(np.sort(h)[None], SIGMA)[0]
    f_one = kde_density(np.array([one]), h, SIGMA)[0]
    f_many = kde_density(np.array([many]), h, SIGMA)[0]
    assert f_one >= f_ref * (1 - 1e-9), (one, f_one, f_ref)
    assert f_many >= f_ref * (1 - 1e-6), (many, f_many, f_ref)
    # Inside the values' hull (the batch search refines in float32: to ~1e-6 count).
    assert min(h) - 1e-9 <= one <= max(h) + 1e-9
    assert min(h) - 1e-5 <= many <= max(h) + 1e-5


def test_all_zero_and_flat_windows_give_their_value():
    assert kde_mode_1d(np.zeros(80), SIGMA) == 0.0
    assert kde_mode_1d(np.full(80, 120.0), SIGMA) == pytest.approx(120.0, abs=1e-9)
    np.testing.assert_allclose(kde_mode_sorted(np.array([[0.0] * 80, [120.0] * 80]), SIGMA), [0.0, 120.0],
                               atol=1e-6)
