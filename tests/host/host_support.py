# SPDX-License-Identifier: MIT
"""A tiny simulated sweep shared by the host and fuzz tests (imported as ``host_support``)."""

import pytest

from tofprox.cli import main

#: A small sweep on the simulator: wrist joints q4..q6 over a grid (degrees), the envelope
#: around the base pose. Shared by the host, fuzz and end-to-end tests. It records the detection
#: channel only (a single-channel sweep, as before nine-zone sweeps; the simulator renders one
#: zone ~5x faster than nine); tests/e2e/test_sweep_zones.py sweeps all nine.
SIM_SWEEP = """
[robot]
spec = "sim"
[sensor]
spec = "sim"
channel = 5
[grid]
joints = [4, 5, 6]
start_deg = {start}
stop_deg = {stop}
step_deg = {step}
base_deg = [0, -90, 90, -90, -45, 0]
[envelope]
min_deg = [-10, -100, 80, -185, -155, -95]
max_deg = [10, -80, 100, -10, 80, 80]
max_speed = 3.0
max_accel = 6.0
[sweep]
channels = [5]
n_frames = {n_frames}
settle_s = 0.2
speed = 3.0
accel = 6.0
"""


def sim_sweep_config(start, stop, step, n_frames) -> str:
    """The :data:`SIM_SWEEP` text for this grid (three values each, degrees)."""
    return SIM_SWEEP.format(start=list(start), stop=list(stop), step=list(step), n_frames=n_frames)


def tiny_config(start6=-30, step6=30, n_frames=3) -> str:
    """A 2×2×2-pose sweep ({n_frames} frames per pose, the q6 range overridable)."""
    return sim_sweep_config((-90, -30, start6), (-60, 0, 0), (30, 30, step6), n_frames)


@pytest.fixture(scope="session")
def tiny(tmp_path_factory):
    """dict: cfg, store, model (+ its calibration for the sim's boot), rec (a live recording)."""
    d = tmp_path_factory.mktemp("tiny")
    cfg = d / "sweep.toml"
    cfg.write_text(tiny_config())
    store, model, rec = d / "ref.sqlite", d / "ref.npz", d / "live.jsonl"
    assert main(["sweep", "--config", str(cfg), "--out", str(store), "--no-progress"]) == 0
    assert main(["build-model", str(store), "--out", str(model)]) == 0
    assert main(["calibrate", "--config", str(cfg), "--model", str(model)]) == 0
    assert main(["live", "--config", str(cfg), "--model", str(model), "--max-frames", "12",
                 "--record", str(rec)]) == 0
    return {"dir": d, "cfg": cfg, "store": store, "model": model, "rec": rec}
