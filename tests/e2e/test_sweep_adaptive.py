# SPDX-License-Identifier: MIT
"""Adaptive reference sweep: refinement goes where the error is relative to the noise, kill +
--resume loses and duplicates nothing (end to end on the simulator through ``tofprox sweep
--adaptive``), and the planner the evaluation runs on rendered frames visits the same poses."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from tofprox.cli import main
from tofprox.errors import ConfigError
from tofprox.method import ReferenceModel
from tofprox.store import CaptureStore
from tofprox.sweep import Grid
from tofprox.method import DetectionParams
from tofprox.sweep_adaptive import (AdaptiveSettings, _pose_stats, coarse_nodes, next_round,
                                     plan_rounds)


def _stored(path) -> int:
    """Poses committed to the store so far (0 while it does not exist yet or is being created)."""
    try:
        with CaptureStore(path, readonly=True) as st:
            return len(st)
    except (ConfigError, sqlite3.Error):
        return 0

def test_coarse_grid_spans_the_range():
    idx = coarse_nodes((7, 7, 5), 3)
    k = np.array(np.unravel_index(idx, (7, 7, 5))).T
    assert len(idx) == 3 * 3 * 3
    for a, c in enumerate((7, 7, 5)):
        assert set(k[:, a]) == ({0, 3, 6} if c == 7 else {0, 3, 4})


def test_refinement_goes_where_the_peak_moves_fast():
    # 2-D candidates; the return moves 4 bins per node for x > 5 and stays put for x <= 5, so
    # only the fast half has interpolation error: every new pose must land there.
    xs, ys = np.meshgrid(np.arange(13.0), np.arange(13.0), indexing="ij")
    nodes = np.stack([xs.ravel(), ys.ravel()], axis=1)
    bins = np.arange(66.0)

    def profile(x, y):
        c = 20.0 + 0.2 * y + (4.0 * (x - 5) if x > 5 else 0.0)
        return np.exp(-0.5 * ((bins - c) / 1.2) ** 2)

    sampled = coarse_nodes((13, 13), 3)
    stats = {i: (profile(*nodes[i]), np.full(66, 1e-6), 10) for i in sampled}
    new = next_round(nodes, sampled, stats, 8)
    assert len(new) == 8 and not set(new) & set(sampled)
    assert (nodes[new, 0] > 3).all(), nodes[new]


def test_refinement_weighs_the_error_by_the_bins_noise():
    # The return moves 4 bins per node on both halves (x < 6 and x > 6), with the same squared
    # interpolation error in counts; on the x < 6 half the bins are 100x noisier, so the same
    # error is 100x fewer sigmas there: every new pose belongs to the quiet half.
    xs, ys = np.meshgrid(np.arange(13.0), np.arange(13.0), indexing="ij")
    nodes = np.stack([xs.ravel(), ys.ravel()], axis=1)
    bins = np.arange(66.0)

    def profile(x, y):
        return np.exp(-0.5 * ((bins - (20.0 + 4.0 * x + 0.2 * y)) / 1.2) ** 2)

    sampled = coarse_nodes((13, 13), 3)
    stats = {i: (profile(*nodes[i]), np.full(66, 1.0 if nodes[i, 0] < 6 else 0.01), 10 ** 6)
             for i in sampled}
    new = next_round(nodes, sampled, stats, 6, var_floor=1e-6)
    assert len(new) == 6 and (nodes[new, 0] > 6).all(), nodes[new]


def test_adaptive_sweep_kill_and_resume(tmp_path, small_config):
    # candidates: the 7 x 7 x 5 = 245 nodes of a 15° grid; coarse grid 3 x 3 x 3 = 27; budget 60
    cfg = small_config(start=(-120, -60, -30), stop=(-30, 30, 30), step=(15, 15, 15), n_frames=4)
    out = tmp_path / "adaptive.sqlite"
    adaptive = ["--adaptive", "--budget", "60", "--no-progress"]
    proc = subprocess.Popen([sys.executable, "-m", "tofprox", "sweep", "--config", str(cfg), "-o", str(out),
                             *adaptive], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _stored(out) < 31 and proc.poll() is None and time.monotonic() < deadline:   # inside round 1
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    with CaptureStore(out, readonly=True) as st:
        before = {i: h.copy() for i, _, h in st.poses()}
        rounds_before = st.meta["adaptive"]["rounds"]
    assert 27 < len(before) < 60 and len(rounds_before) >= 2

    assert main(["sweep", "--config", str(cfg), "-o", str(out), *adaptive]) == 1     # exists
    killed_model = tmp_path / "killed.npz"
    assert main(["build-model", str(out), "-o", str(killed_model)]) == 1           # unfinished
    assert not killed_model.exists()
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--resume", *adaptive]) == 0

    with CaptureStore(out, readonly=True) as st:
        poses = {i: h for i, _, h in st.poses()}
        rounds = st.meta["adaptive"]["rounds"]
        model = ReferenceModel.from_store(st, progress=False)
    planned = [i for r in rounds for i in r]
    assert len(planned) == len(set(planned)) == 60            # budget met, no pose planned twice
    assert sorted(poses) == sorted(planned)                   # every planned pose stored once
    assert rounds[:len(rounds_before) - 1] == rounds_before[:-1] and rounds[len(rounds_before) - 1] == rounds_before[-1]
    for i, h in before.items():
        np.testing.assert_array_equal(poses[i], h)            # nothing recorded was lost
    assert all(h.shape == (4, 128) for h in poses.values())
    # The evaluation plans on rendered frames (plan_rounds): given the frames this sweep stored,
    # it chooses the very rounds the sweep visited.
    with CaptureStore(out, readonly=True) as st:
        stats, floor = _pose_stats(st, DetectionParams(), set(rounds[0]))
        grid = Grid(**{k: tuple(v) for k, v in st.meta["grid"].items()})
    assert grid.count == (7, 7, 5)
    nodes = np.stack([grid.q_of(i)[list(grid.joints)] for i in range(grid.n_poses)])
    assert plan_rounds(nodes, grid.count, AdaptiveSettings(budget=60), stats.__getitem__, floor) == rounds
    assert model.grid is None and model.J.shape == (60, 3)    # scattered model of the stored poses
    other = ["--adaptive", "--budget", "70", "--no-progress"]
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--resume", *other]) == 1  # refused
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--resume", *adaptive]) == 0  # no-op
    with CaptureStore(out, readonly=True) as st:
        assert len(st) == 60
    # The finished adaptive store builds a model from the command line too: the scattered
    # model of exactly its stored poses.
    built = tmp_path / "adaptive.npz"
    assert main(["build-model", str(out), "-o", str(built)]) == 0
    cli_model = ReferenceModel.load(built)
    assert cli_model.grid is None and cli_model.J.shape == (60, 3)
    np.testing.assert_array_equal(cli_model.M, model.M)


def test_budget_needs_adaptive_and_must_be_positive(tmp_path, small_config, capsys):
    cfg = small_config(step=(15, 15, 15))
    out = tmp_path / "x.sqlite"
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--budget", "10"]) == 1
    assert "add --adaptive" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # an argparse usage error: one line, exit 2
        main(["sweep", "--config", str(cfg), "-o", str(out), "--adaptive", "--budget", "0"])
    assert exc.value.code == 2
    assert "--budget: 0 must be at least 1" in capsys.readouterr().err and not out.exists()
