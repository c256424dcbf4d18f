# SPDX-License-Identifier: MIT
"""Helpers of the tofprox-detector tests: reference models over one joint (q6)."""

import numpy as np

from tofprox.method import DetectionParams, GridSpec, ReferenceModel

BINS = np.arange(128)


def q6(values) -> np.ndarray:
    """(N, 6) joint states with q6 = values (rad), the other joints 0."""
    q = np.zeros((len(values), 6))
    q[:, 5] = values
    return q


def render_robot(q6v: np.ndarray, dc: float = 100.0) -> np.ndarray:
    """(N, 128) mean counts: ambient dc, a robot return at bin 40 + 1 bin per 0.2 rad of q6."""
    peak = 40.0 + q6v / 0.2
    return dc + 3e4 * np.exp(-0.5 * ((BINS[None] - peak[:, None]) / 1.2) ** 2)


def model_1d(render, grid: GridSpec, params: DetectionParams, seed: int, n_frames: int = 40) -> ReferenceModel:
    """A model over q6 from Poisson frames of ``render(q6 (N,)) -> (N, 128)`` mean counts."""
    rng = np.random.default_rng(seed)
    J = grid.nodes()
    hists = rng.poisson(render(J[:, 0])[:, None, :], (len(J), n_frames, 128))
    return ReferenceModel.from_arrays(J, hists, params=params, joint_indices=(5,))


def assert_same_segments(a, b) -> None:
    """Two tuples of Segments agree: bins exactly, distance and sub-bin position to 1e-9 (the
    one-frame and batch paths round differently)."""
    assert [s[:3] for s in a] == [s[:3] for s in b]
    np.testing.assert_allclose([s[3:] for s in a], [s[3:] for s in b], rtol=0, atol=1e-9)
