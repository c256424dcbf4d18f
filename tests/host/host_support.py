# SPDX-License-Identifier: MIT
"""A tiny simulated sweep shared by the host and fuzz tests (imported as ``host_support``)."""

import pytest

from tofprox.cli import main

#: The joint box around the simulator's base pose, with the motion caps.
_ENVELOPE = """[envelope]
min_deg = [-10, -100, 80, -185, -155, -95]
max_deg = [10, -80, 100, -10, 80, 80]
max_speed = 3.0
max_accel = 6.0
"""
#: A small sweep on the simulator: wrist joints q4..q6 over a grid (degrees), the envelope
#: around the base pose. Shared by the host, fuzz and end-to-end tests. It records the detection
#: channel only by default (a single-channel sweep, as before nine-zone sweeps; the simulator
#: renders one zone ~5x faster than nine); tests/e2e/test_sweep_zones.py sweeps all nine.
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
{envelope}[sweep]
{channels}n_frames = {n_frames}
settle_s = 0.2
speed = 3.0
accel = 6.0
"""


def sim_sweep_config(start, stop, step, n_frames, channels=(5,)) -> str:
    """The :data:`SIM_SWEEP` text for this grid (three values each, degrees); ``channels``
    recorded (None: no ``[sweep].channels``, i.e. the default, all nine zones)."""
    line = "" if channels is None else f"channels = {list(channels)}\n"
    return SIM_SWEEP.format(start=list(start), stop=list(stop), step=list(step), n_frames=n_frames,
                            channels=line, envelope=_ENVELOPE)


#: Calibrate + live on the simulator (the envelope of SIM_SWEEP).
SIM_LIVE = """
[robot]
spec = "sim"
[sensor]
spec = "sim"
[live]
model = "{model}"
[calibrate]
n_frames = {n_frames}
settle_s = 0.5
speed = 1.0
accel = 1.0
{envelope}[sim]
power_cycles = {cycles}
{sim}"""


def sim_live_config(model, cycles=0, n_frames=50, sim="") -> str:
    """:data:`SIM_LIVE` for ``model``: ``cycles`` power cycles, ``n_frames`` calibration frames,
    ``sim`` more lines of ``[sim]`` (``pose_deg``, ``objects``)."""
    return SIM_LIVE.format(model=model, cycles=cycles, n_frames=n_frames, sim=sim,
                           envelope=_ENVELOPE)


def sweep_killed(cfg, out, after_poses: int, timeout_s: float = 90.0) -> None:
    """Run ``tofprox sweep --config cfg -o out`` in a child process and SIGKILL it once
    ``after_poses`` poses are stored (asserts it was still running then)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "tofprox", "sweep", "--config", str(cfg),
                             "-o", str(out), "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + timeout_s
    while stored_poses(out) < after_poses and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be killed; enlarge the grid"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)


def stored_poses(path) -> int:
    """Poses committed to the capture store at ``path`` so far (0 while it cannot be read), read
    with SQL while a sweep may still be writing it."""
    import sqlite3

    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1)
        n = db.execute("SELECT COUNT(*) FROM poses").fetchone()[0]
        db.close()
        return n
    except sqlite3.Error:
        return 0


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
