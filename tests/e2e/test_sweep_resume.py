# SPDX-License-Identifier: MIT
"""Crash-resume: SIGKILL a sweep mid-run, resume it; every pose exactly once with all frames."""

import sqlite3

import numpy as np

from tofprox.cli import main
from tofprox.store import CaptureStore

from host_support import sweep_killed


def test_sigkill_then_resume(tmp_path, small_config):
    # 5 x 5 x 4 = 100 poses of 6 frames
    cfg = small_config(start=(-150, -90, -60), stop=(-30, 30, 30), step=(30, 30, 30), n_frames=6)
    out = tmp_path / "ref.sqlite"
    sweep_killed(cfg, out, after_poses=10)
    db = sqlite3.connect(out)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    orphans = db.execute("SELECT COUNT(*) FROM frames WHERE pose_index NOT IN "
                         "(SELECT pose_index FROM poses)").fetchone()[0]
    assert orphans == 0  # no half-written pose
    db.close()
    with CaptureStore(out, readonly=True) as st:
        before = {i: h.copy() for i, _, h in st.poses()}
    assert 10 <= len(before) < 100
    print(f"\nSIGKILL after {len(before)} of 100 poses; resuming")

    # Without --resume the existing store is refused, and nothing is touched.
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--no-progress"]) == 1
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--resume", "--no-progress"]) == 0

    with CaptureStore(out, readonly=True) as st:
        poses = list(st.poses())
        assert sorted(i for i, _, _ in poses) == list(range(100))  # each exactly once
        for i, q, h in poses:
            assert h.shape == (6, 128)
            np.testing.assert_allclose(q, st_q(st, i))
            if i in before:
                np.testing.assert_array_equal(h, before[i])  # nothing recorded was lost
    db = sqlite3.connect(out)
    per_pose = db.execute("SELECT pose_index, COUNT(*) FROM frames GROUP BY pose_index").fetchall()
    assert len(per_pose) == 100 and {n for _, n in per_pose} == {6}


def st_q(st, i):
    from tofprox.sweep import Grid
    g = st.meta["grid"]
    return Grid(tuple(g["joints"]), tuple(g["start"]), tuple(g["step"]), tuple(g["count"]),
                tuple(g["base_q"])).q_of(i)


def test_resume_refuses_a_different_grid(tmp_path, small_config, capsys):
    out = tmp_path / "ref.sqlite"
    cfg = small_config(n_frames=3)
    assert main(["sweep", "--config", str(cfg), "-o", str(out), "--no-progress"]) == 0
    other = small_config(step=(30, 30, 15), stop=(-60, 0, 30), n_frames=3, name="other.toml")
    assert main(["sweep", "--config", str(other), "-o", str(out), "--resume",
                 "--no-progress"]) == 1
    assert "grid differs" in capsys.readouterr().err


def test_build_model_refuses_incomplete_sweep(tmp_path, small_config, capsys):
    out = tmp_path / "ref.sqlite"
    assert main(["sweep", "--config", str(small_config(n_frames=3)), "-o", str(out),
                 "--no-progress"]) == 0
    db = sqlite3.connect(out)
    db.execute("DELETE FROM frames WHERE pose_index = 5")
    db.execute("DELETE FROM poses WHERE pose_index = 5")
    db.commit()
    db.close()
    assert main(["build-model", str(out), "-o", str(tmp_path / "m.npz")]) == 1
    err = capsys.readouterr().err
    assert "26 of 27 poses" in err and "missing pose 5" in err and "--resume" in err
    assert main(["sweep", "--config", str(small_config(n_frames=3)), "-o", str(out), "--resume",
                 "--no-progress"]) == 0
    assert main(["build-model", str(out), "-o", str(tmp_path / "m.npz")]) == 0
