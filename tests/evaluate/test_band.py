# SPDX-License-Identifier: MIT
"""`tofprox eval --band`: one run per mount, in parallel with the same numbers as serially."""

import json

import pytest

from tofprox.cli import main
from tofprox.evaluate import config_from_dict, default_config_path, load_config
from tofprox.evaluate.band import run_band

TINY_BAND = {
    "preset": "quick",
    "run": {"seed": 3, "chunk": 16},
    "reference": {"step_deg": [45.0, 45.0, 45.0], "count": [4, 5, 4], "n_frames": 4, "calibration_frames": 6},
    "self_detection": {"n_poses": 24, "subsample": [1]},
    "true_positive": {"n_captures": 22},
    "roc": {"t_values": [1e-3, 1e-1], "c_values": [4, 8]},
    "experiments": {"run": ["self_detection", "true_positive", "roc"]},
    "mount": {"band": [{"x_m": -0.07, "height_m": 0.04, "tilt_deg": -3.54, "yaw_deg": 8.0}]},
}


@pytest.mark.slow
def test_parallel_band_equals_serial_and_mounts_matter(tmp_path):
    cfg = config_from_dict(TINY_BAND, source="tiny-band")
    serial = run_band(cfg, tmp_path / "serial", workers=1, progress=False)
    parallel = run_band(cfg, tmp_path / "parallel", workers=2, progress=False)
    assert serial.figures == parallel.figures
    for i in range(2):
        a = json.loads((tmp_path / "serial" / f"mount-{i}" / "results" / "roc.json").read_text())
        b = json.loads((tmp_path / "parallel" / f"mount-{i}" / "results" / "roc.json").read_text())
        a.pop("runtime_s"), b.pop("runtime_s")
        assert a == b
    assert serial.figures[0] != serial.figures[1]  # yaw 4° vs 8°: the mount changes the result
    text = serial.report.read_text()
    assert "[" in text and "yaw 8°" in text and "TPR at matched FPR" in text


def test_default_preset_is_shipped_and_valid():
    path = default_config_path()
    assert path.is_file() and path.suffix == ".toml"  # found by pyproject's "**/*.toml" package-data rule
    cfg = load_config(path)
    assert cfg.preset == "full" and len(cfg["mount"]["band"]) >= 4


def test_bad_mount_is_refused_with_the_key_named():
    bad = dict(TINY_BAND, mount={"nominal": {"x_m": -0.07, "height_m": 0.04, "tilt_deg": -3.54, "yaw_deg": 40.0}})
    with pytest.raises(Exception, match="yaw_deg"):
        config_from_dict(bad, source="bad")


def test_eval_cli_refuses_negative_workers(tmp_path, capsys):
    rc = main(["eval", "--quick", "--band", "--workers", "-1", "--out", str(tmp_path / "x")])
    assert rc != 0
    assert "workers" in capsys.readouterr().err


def test_mount_rule_picks_the_self_detection_rate_closest_to_the_papers():
    from tofprox.evaluate.band import nominal_by_rule

    key, coarse = "self-detection FPR, kuhn, full grid", "self-detection FPR, kuhn, coarsest grid"
    assert nominal_by_rule([{key: 0.10}, {key: 0.004}, {key: 0.0}]) == 1
    assert nominal_by_rule([{key: 0.0}, {key: 0.004}]) == 1      # 0.004 is nearer 0.002 than 0 is
    assert nominal_by_rule([{key: 0.002}, {key: 0.002}]) == 0    # ties: the earlier mount
    # A mount blind to the wrist (no rise with coarser grids) is not eligible, however close.
    assert nominal_by_rule([{key: 0.002, coarse: 0.002}, {key: 0.03, coarse: 0.2}]) == 1
    assert nominal_by_rule([{key: 0.0, coarse: 0.0}, {key: 0.0, coarse: 0.02}, {key: 0.015, coarse: 0.17}]) == 1


def test_a_run_rendered_by_worker_processes_equals_the_serial_run(tmp_path):
    from tofprox.evaluate import run_evaluation

    cfg = config_from_dict(dict(TINY_BAND, experiments={"run": ["self_detection", "true_positive"]}),
                           source="tiny-workers")
    serial = run_evaluation(cfg, tmp_path / "serial", progress=False, workers=1)
    pooled = run_evaluation(cfg, tmp_path / "pooled", progress=False, workers=2)
    for name in ("self_detection", "true_positive"):
        a, b = dict(serial.results[name]), dict(pooled.results[name])
        a.pop("runtime_s"), b.pop("runtime_s")
        assert a == b
    for chunk in sorted((tmp_path / "serial" / "cache" / "tpr").glob("chunk-*.npz")):
        import numpy as np
        x, y = np.load(chunk), np.load(tmp_path / "pooled" / "cache" / "tpr" / chunk.name)
        assert x.files == y.files and "zones" in x.files   # every zone of the object captures
        for key in x.files:
            np.testing.assert_array_equal(x[key], y[key])
