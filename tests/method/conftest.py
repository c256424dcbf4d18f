# SPDX-License-Identifier: MIT
"""Shared fixtures for the method tests: a small synthetic grid of robot-only histograms."""

import numpy as np
import pytest

from tofprox.method import GridSpec, ReferenceModel

BINS = np.arange(128)


def _robot_mean(q_sel: np.ndarray) -> np.ndarray:
    """Noise-free (N, 128) robot histogram whose peak moves smoothly with the 3 model joints."""
    peak = 25.0 + 3.0 * np.sin(q_sel[:, 0]) + 2.0 * np.cos(q_sel[:, 1]) + 0.5 * q_sel[:, 2]
    return (100.0 + 5e4 * np.exp(-0.5 * ((BINS[None] - peak[:, None]) / 1.2) ** 2)
            + 40.0 * np.exp(-0.5 * ((BINS[None] - 14.0) / 1.0) ** 2))


@pytest.fixture(scope="session")
def robot_mean():
    return _robot_mean


@pytest.fixture(scope="session")
def small_grid() -> GridSpec:
    return GridSpec((3, 4, 5), (-2.5, -1.5, -0.5), (0.25, 0.25, 0.25), (4, 5, 4))


@pytest.fixture(scope="session")
def small_model(small_grid) -> ReferenceModel:
    rng = np.random.default_rng(1)
    J = small_grid.nodes()
    hists = rng.poisson(_robot_mean(J)[:, None, :], (len(J), 30, 128))
    return ReferenceModel.from_arrays(J, hists, metadata={"sensor_id": "test"})
