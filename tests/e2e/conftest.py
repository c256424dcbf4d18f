# SPDX-License-Identifier: MIT
"""Shared helpers of the end-to-end tests: small sim sweep configs."""

import pytest

from host_support import sim_live_config, sim_sweep_config


@pytest.fixture
def small_config(tmp_path):
    """Write a small sim sweep config; returns a function(**overrides) -> path."""
    def make(start=(-120, -60, -30), stop=(-60, 0, 30), step=(30, 30, 30), n_frames=5,
             name="sweep.toml"):
        path = tmp_path / name
        path.write_text(sim_sweep_config(start, stop, step, n_frames))
        return path
    return make


@pytest.fixture
def live_config(tmp_path):
    """Write a sim calibrate + live config for ``model``; returns a function -> path."""
    def make(model, cycles=0, n_frames=50, sim="", name=None):
        """``sim``: more lines of ``[sim]`` (``pose_deg``, ``objects``)."""
        path = tmp_path / (name or f"live{cycles}.toml")
        path.write_text(sim_live_config(model, cycles, n_frames, sim))
        return path
    return make
