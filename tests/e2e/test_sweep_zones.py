# SPDX-License-Identifier: MIT
"""All nine zones end to end on the simulator: a sweep of every zone (the default), killed and
resumed; a model per zone; one calibration per zone from the same frames; live and replay
fused over the zones.

The truth is the simulator's own rendering, not tofprox's detection: which zones an object
reaches is read from the simulated sensor's noise-free mean histograms with and without the
object, and its distance from the object's placement on the link."""

import json
import sqlite3

import numpy as np
import pytest

from tofprox.cli import main
from tofprox.method import ReferenceModel
from tofprox.store import CaptureStore

from host_support import sim_live_config, sim_sweep_config, stored_poses, sweep_killed

ZONES = list(range(1, 10))
N_FRAMES = 4
# 3 x 3 x 3 poses around the simulator's base pose; no [sweep].channels: all nine zones.
SWEEP = sim_sweep_config((-120, -60, -30), (-60, 0, 30), (30, 30, 30), N_FRAMES, channels=None)
POSE_DEG = [0, -90, 90, -90, -30, 0]         # a node of the grid (q4 -90, q5 -30, q6 0)
# A hand 12 cm along the forearm, 6 cm above the tube: it is seen by an edge column of the 3x3
# map, not by the centre zone 5 the paper watches (asserted from the rendering below).
HAND = {"kind": "hand", "distance_m": 0.12, "proximity_m": 0.06, "lateral_m": 0.0}
HAND_TOML = ('objects = [{ kind = "hand", distance_m = 0.12, proximity_m = 0.06, '
             'lateral_m = 0.0 }]')


def live_text(model, objects=""):
    """Calibrate + live on the simulator, the arm held at :data:`POSE_DEG`."""
    return sim_live_config(model, n_frames=20, sim=f"pose_deg = {POSE_DEG}\n{objects}\n")


def _raw(path, channel):
    """(pose q (P, 6), hists (P, F, 128)) of one channel, read with SQL, not the store's code."""
    db = sqlite3.connect(path)
    qs = [json.loads(r[0]) for r in
          db.execute("SELECT q_target FROM poses ORDER BY pose_index")]
    blobs = db.execute("SELECT counts FROM frames WHERE channel = ? "
                       "ORDER BY pose_index, frame_index", (channel,)).fetchall()
    db.close()
    h = np.frombuffer(b"".join(b[0] for b in blobs), dtype="<u4").reshape(len(qs), -1, 128)
    return np.array(qs), h


def truth_zones(obj, pose_deg):
    """Zones (channels) the object reaches in the simulator's noise-free rendering, strongest
    first, and the object's true distance, m."""
    from tofprox.backends import open_backends
    from tofprox.interfaces import SensorConfig
    from tofprox.simscenario import SimScenario

    with open_backends("sim", "sim") as b:
        b.sensor.configure(SensorConfig(channel_mask=0x3FE))
        b.robot.move_to(np.radians(pose_deg), 1.0, 2.0)
        b.sensor.measure()
        bare = {c: m.copy() for c, m in b.sensor.last_mean.items()}
        scene = SimScenario.from_config({"objects": [obj]})
        scene.update(b.world, 0.0)
        b.sensor.measure()
        signal_ = {c: float(np.abs(b.sensor.last_mean[c] - bare[c]).sum()) for c in ZONES}
    top = max(signal_.values())
    seen = sorted((c for c in ZONES if signal_[c] > 0.05 * top), key=lambda c: -signal_[c])
    return seen, scene.truth_m(0.0)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A nine-zone sweep SIGKILLed after a few poses and resumed; models and calibrations."""
    d = tmp_path_factory.mktemp("zones")
    cfg = d / "sweep.toml"
    cfg.write_text(SWEEP)
    store, model = d / "ref.sqlite", d / "ref.npz"
    sweep_killed(cfg, store, after_poses=4)
    killed_at = stored_poses(store)
    with CaptureStore(store, readonly=True) as st:
        before = {c: {i: h.copy() for i, _, h in st.poses(c)} for c in (1, 5, 9)}
    assert main(["sweep", "--config", str(cfg), "-o", str(store), "--resume", "--channels", "5",
                 "--no-progress"]) == 1                    # another channel set: refused
    assert main(["sweep", "--config", str(cfg), "-o", str(store), "--resume",
                 "--no-progress"]) == 0
    assert main(["build-model", str(store), "-o", str(model)]) == 0
    live_cfg = d / "calibrate.toml"
    live_cfg.write_text(live_text(model))
    assert main(["calibrate", "--config", str(live_cfg)]) == 0
    return {"dir": d, "cfg": cfg, "store": store, "model": model, "before": before,
            "killed_at": killed_at}


def test_sweep_records_every_zone_and_resume_keeps_each_pose_once(swept, capsys):
    store = swept["store"]
    assert 4 <= swept["killed_at"] < 27
    db = sqlite3.connect(store)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    per = db.execute("SELECT pose_index, channel, COUNT(*), COUNT(DISTINCT sequence) FROM frames "
                     "GROUP BY pose_index, channel").fetchall()
    assert {(p, c) for p, c, _, _ in per} == {(p, c) for p in range(27) for c in ZONES}
    assert {(n, k) for _, _, n, k in per} == {(N_FRAMES, N_FRAMES)}
    # frame i of every channel is one measurement (the same sequence number)
    mixed = db.execute("SELECT COUNT(*) FROM (SELECT pose_index, frame_index FROM frames GROUP "
                       "BY pose_index, frame_index HAVING COUNT(DISTINCT sequence) > 1)").fetchone()
    assert mixed[0] == 0
    db.close()
    with CaptureStore(store, readonly=True) as st:
        assert st.channels == tuple(ZONES) and st.detection_channel == 5 and st.verify() == []
        for c, old in swept["before"].items():
            now = {i: h for i, _, h in st.poses(c)}
            for i, h in old.items():
                np.testing.assert_array_equal(now[i], h)   # nothing recorded before the kill lost


def test_a_model_per_zone_equals_one_built_from_that_channels_raw_frames(swept):
    model_path = swept["model"]
    zones_dir = model_path.with_name("ref.zones")
    assert sorted(p.name for p in zones_dir.glob("*.npz")) == \
        [f"channel-{c}.npz" for c in ZONES if c != 5]
    for c in (1, 5, 7):
        m = ReferenceModel.load(model_path if c == 5 else zones_dir / f"channel-{c}.npz")
        assert m.metadata["channel"] == c
        q, h = _raw(swept["store"], c)
        ref = ReferenceModel.from_arrays(q, h)
        np.testing.assert_allclose(m.M, ref.M, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(m.V, ref.V, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(m.m1_raw, ref.m1_raw)
    m1, m7 = (ReferenceModel.load(zones_dir / f"channel-{c}.npz") for c in (1, 7))
    assert not np.allclose(m1.M, m7.M)                     # the zones see different things


def test_build_model_names_the_recorded_channels(swept, tmp_path, capsys):
    assert main(["build-model", str(swept["store"]), "-o", str(tmp_path / "m.npz"),
                 "--channels", "0"]) == 1
    assert "did not record channel 0: its sweep recorded channels 1, 2, 3, 4, 5, 6, 7, 8, 9" \
        in capsys.readouterr().err


def test_calibrate_writes_one_calibration_per_zone_from_the_same_frames(swept):
    from tofprox.method import Calibration

    d = swept["dir"]
    files = {5: list(d.glob("ref.calib/sensor-*/boot-1.npz"))}
    for c in ZONES:
        if c != 5:
            files[c] = list(d.glob(f"ref.zones/channel-{c}.calib/sensor-*/boot-1.npz"))
    assert all(len(f) == 1 for f in files.values()), files
    calibs = {c: Calibration.load(f[0]) for c, f in files.items()}
    assert {c: k.metadata["channel"] for c, k in calibs.items()} == {c: c for c in ZONES}
    assert len({k.h_calib.tobytes() for k in calibs.values()}) == 9   # each zone its own offset


def _live(swept, tmp_path, capsys, objects, args):
    cfg = tmp_path / "live.toml"
    cfg.write_text(live_text(swept["model"], objects))
    capsys.readouterr()
    assert main(["live", "--config", str(cfg), *args]) == 0
    return cfg, [json.loads(x) for x in capsys.readouterr().out.splitlines()]


def test_live_fused_reports_the_object_in_its_off_centre_zone_and_replays(swept, tmp_path,
                                                                          capsys):
    seen, truth = truth_zones(HAND, POSE_DEG)
    assert 5 not in seen and seen                          # off-centre: the paper's zone is blind
    rec = tmp_path / "hand.mcap"
    cfg, lines = _live(swept, tmp_path, capsys, HAND_TOML,
                       ["--zones", "all", "--max-frames", "12", "--record", str(rec),
                        "--plot-out", str(tmp_path / "zones.png")])
    assert len(lines) == 12
    assert (tmp_path / "zones.png").stat().st_size > 10_000   # the closest zone's frame, drawn
    hits = [r for r in lines if r["distance_m"] is not None]
    assert len(hits) >= 11
    for r in hits:
        assert r["channel"] in seen, (r["channel"], seen)
        assert abs(r["distance_m"] - truth) < 0.03, (r["distance_m"], truth)
        assert r["zones"][str(r["channel"])] == r["distance_m"]
        assert r["distance_m"] == min(d for d in r["zones"].values() if d is not None)
    # the default stays the model's one zone (5), which does not see the hand
    capsys.readouterr()
    assert main(["live", "--config", str(cfg), "--max-frames", "12"]) == 0
    single = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert len(single) == 12 and "zones" not in single[0]
    assert sum(r["distance_m"] is not None for r in single) <= 1
    # replay of the nine-zone recording gives the same fused records
    assert main(["replay", str(rec), "--model", str(swept["model"]), "--zones", "all"]) == 0
    replayed = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [(r["distance_m"], r["channel"]) for r in replayed] == \
        [(r["distance_m"], r["channel"]) for r in lines]
    # a recording of one zone cannot be replayed over nine: refused, naming what it holds
    from tofprox.interfaces import ChannelHistogram
    from tofprox.recording import RecordingWriter, open_recording

    src, one = open_recording(rec), tmp_path / "one-zone.jsonl"
    with RecordingWriter(one, src.device, src.config, src.robot, src.transport_latency_s) as w:
        for ev in src.events():
            if not isinstance(ev, ChannelHistogram):
                w.joint(ev)
            elif ev.channel == 5:
                w.histogram(ev)
    assert main(["replay", str(one), "--model", str(swept["model"]), "--zones", "all"]) == 1
    assert "holds histograms of channel 5 only, not of zone 1, 2, 3, 4, 6, 7, 8, 9" in \
        capsys.readouterr().err
    # tofprox's detector, fused the same way, finds it in the same zones
    assert main(["replay", str(rec), "--model", str(swept["model"]), "--zones", "all",
                 "--method", "tofprox"]) == 0
    mine = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    found = [r for r in mine if r["distance_m"] is not None]
    assert len(found) >= 11
    assert all(r["channel"] in seen and abs(r["distance_m"] - truth) < 0.03 for r in found)


def test_robot_only_gives_no_fused_detection(swept, tmp_path, capsys):
    _, lines = _live(swept, tmp_path, capsys, "", ["--zones", "all", "--max-frames", "12"])
    assert len(lines) == 12 and all(r["q"] is not None for r in lines)
    assert sum(r["distance_m"] is not None for r in lines) == 0
    assert all(set(r["zones"]) == {str(c) for c in ZONES} for r in lines)


def test_zones_without_models_are_named(swept, tmp_path, capsys):
    single = tmp_path / "one.npz"
    assert main(["build-model", str(swept["store"]), "-o", str(single), "--channels", "5"]) == 0
    cfg = tmp_path / "live.toml"
    cfg.write_text(live_text(single))
    capsys.readouterr()
    assert main(["live", "--config", str(cfg), "--zones", "all", "--max-frames", "2"]) == 1
    err = capsys.readouterr().err
    assert "no model of zone 1, 2, 3, 4, 6, 7, 8, 9" in err and "zones with a model: 5" in err


def test_export_writes_every_recorded_channel(swept, tmp_path):
    from tofprox.recording import read_recording

    bag = tmp_path / "sweep.mcap"
    assert main(["export", str(swept["store"]), "-o", str(bag), "--no-progress"]) == 0
    frames = read_recording(bag).histograms
    assert len(frames) == 27 * N_FRAMES * 9
    by_seq = {}
    for f in frames:
        by_seq.setdefault(f.sequence, {})[f.channel] = f.histogram()
    assert all(set(h) == set(ZONES) for h in by_seq.values())
    q, raw = _raw(swept["store"], 7)
    exported = np.stack([by_seq[s][7] for s in sorted(by_seq)])
    # the same histograms (capture order, not pose order: compare as sets of rows)
    assert sorted(map(bytes, exported.astype("<u4"))) == \
        sorted(map(bytes, raw.reshape(-1, 128).astype("<u4")))
