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
    if not shared_external_dir().is_dir():  # only the absent folder skips; a missing file fails
        pytest.skip(f"real captures not available: {shared_external_dir()} is absent (../shared/external)")
    caps = load_uw_json(path)
    assert len(caps) == 159
    assert caps.ground_truth_m.min() == pytest.approx(0.005)
    assert caps.ground_truth_m.max() == pytest.approx(0.40)  # 0.5-40 cm, as the README says
    assert caps.zones.shape == (159, 9, 128) and caps.zones.min() >= 0
    assert int(np.argmax(caps.reference.mean(axis=0))) == 14


def test_onchip_results_and_absent_ground_truth(tmp_path):
    rec = _record(3)
    del rec["dist_to_plane"]
    rec["distances"] = [{"depths_1": list(range(9)), "depths_2": [5] * 9,
                         "confs_1": [200] * 9, "confs_2": [9] * 9}]
    bare = _record(4)
    del bare["dist_to_plane"]
    bare["distances"] = []  # no on-chip result: zeros, as the format documents ("0 = none")
    path = tmp_path / "caps.json"
    path.write_text(json.dumps([rec, bare]))
    caps = load_uw_json(path)
    assert caps.ground_truth_m is None
    np.testing.assert_array_equal(caps.onchip_depth_mm[0], [list(range(9)), [5] * 9])
    np.testing.assert_array_equal(caps.onchip_confidence[0], [[200] * 9, [9] * 9])
    np.testing.assert_array_equal(caps.onchip_depth_mm[1], 0)
    assert caps.zones[1, 8, 127] == 4 and caps.pose.shape == (2, 4, 4)


@pytest.mark.parametrize("content, words", [
    ("[]", "non-empty JSON list"),
    ('{"hists": []}', "non-empty JSON list"),
    (json.dumps([{k: v for k, v in _record(1).items() if k != "reference_hist"}]), "reference_hist"),
    (json.dumps([_record(1), {**_record(2), "hists": [[1] * 128] * 8}]), "not in the UW capture format"),
], ids=["empty", "not_a_list", "missing_field", "ragged"])
def test_malformed_files_are_reported_with_the_path(tmp_path, content, words):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ConfigError, match=words) as err:
        load_uw_json(path)
    assert str(path) in str(err.value)


def test_a_file_that_is_not_json_is_a_config_error(tmp_path):
    path = tmp_path / "garbled.json"
    path.write_text('[{"hists": [1, 2')
    with pytest.raises(ConfigError, match="garbled.json"):
        load_uw_json(path)
