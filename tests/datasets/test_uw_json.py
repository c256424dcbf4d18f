# SPDX-License-Identifier: MIT
"""Reading the UW capture JSON format."""

import json

import numpy as np
import pytest

from tofprox.datasets import load_uw_json, shared_external_dir
from tofprox.datasets.uw_json import PLANAR_SET
from tofprox.errors import ConfigError


def _record(i):
    return {"hists": [[i] * 128] * 9, "reference_hist": [7] * 128, "pose": np.eye(4).tolist(),
            "joint_angles": [0.0] * 6, "dist_to_plane": 0.01 * i,
            "distances": [{"depths_1": [10] * 9, "depths_2": [0] * 9,
                           "confs_1": [255] * 9, "confs_2": [0] * 9}]}


def test_reads_synthetic_file(tmp_path):
    path = tmp_path / "caps.json"
    path.write_text(json.dumps([_record(1), _record(2)]))
    caps = load_uw_json(path)
    assert len(caps) == 2
    assert caps.channels().shape == (2, 10, 128)
    assert caps.channels()[1, 0, 0] == 7 and caps.channels()[1, 3, 5] == 2
    np.testing.assert_allclose(caps.ground_truth_m, [0.01, 0.02])


def test_bad_shape_is_reported(tmp_path):
    rec = _record(1)
    rec["hists"] = [[1] * 64] * 9
    path = tmp_path / "bad.json"
    path.write_text(json.dumps([rec]))
    with pytest.raises(ConfigError, match="shape"):
        load_uw_json(path)


def test_missing_file_names_path(tmp_path):
    with pytest.raises(ConfigError, match="no UW capture file"):
        load_uw_json(tmp_path / "nope.json")


def test_real_planar_set():
    path = shared_external_dir() / PLANAR_SET
    if not path.is_file():
        pytest.skip(f"real captures not available: {path} is absent (../shared/external)")
    caps = load_uw_json(path)
    assert len(caps) == 159
    assert caps.ground_truth_m.min() == pytest.approx(0.005)
    assert int(np.argmax(caps.reference.mean(axis=0))) == 14
