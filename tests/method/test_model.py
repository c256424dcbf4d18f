# SPDX-License-Identifier: MIT
"""ReferenceModel: building from arrays and from a capture store, queries, subsampling, storage."""

import numpy as np
import pytest

from tofprox.errors import ConfigError, OutOfRangeError
from tofprox.method import DetectionParams, GridSpec, ReferenceModel, calibrate
from tofprox.method._model import pose_statistics


class FakeStore:
    """The two members of the CaptureStore contract (APIS.md): ``meta`` and ``poses()``."""

    def __init__(self, grid, q_all, hists, order):
        self.meta = {"grid": grid.to_dict(), "sensor_id": "tmf-1", "boot_counter": 3,
                     "firmware_version": "0.1.0", "protocol_version": [1, 0],
                     "n_frames": hists.shape[1]}
        self._rows = [(int(i), q_all[i], hists[i]) for i in order]

    def poses(self):
        return iter(self._rows)


def test_from_arrays_statistics_and_grid_order(small_grid, robot_mean):
    rng = np.random.default_rng(0)
    J = small_grid.nodes()
    perm = rng.permutation(len(J))
    hists = rng.poisson(robot_mean(J)[:, None, :], (len(J), 5, 128))
    model = ReferenceModel.from_arrays(J[perm], hists[perm])      # capture order != grid order
    assert model.grid.count == small_grid.count
    mean, var, _ = pose_statistics(hists[7], DetectionParams())
    np.testing.assert_allclose(model.M[7], mean)
    np.testing.assert_allclose(model.V[7], var)
    np.testing.assert_allclose(model.m1_raw, hists[perm[0]].mean(axis=0))
    np.testing.assert_allclose(model.j1, J[perm[0]])
    mu, var_q = model.expected(np.r_[0, 0, 0, J[7]])
    np.testing.assert_allclose(mu, mean, atol=1e-12)
    assert model.M.shape == (len(J), 80) and model.bins == (1, 80)


def test_expected_batched_and_out_of_range(small_model):
    q = np.array(small_model.grid.start) + 0.3 * np.array(small_model.grid.step)
    mu, var = small_model.expected(np.stack([q, q]))
    assert mu.shape == (2, 80) and (var >= 0).all()
    for method in ("kuhn", "delaunay", "nearest"):
        with pytest.raises(OutOfRangeError, match="outside the sampled range"):
            small_model.expected(q - 1.0, method=method)


def test_from_store_matches_from_arrays(small_grid, robot_mean):
    rng = np.random.default_rng(2)
    J = small_grid.nodes()
    q_all = np.zeros((len(J), 6))
    q_all[:, 3:] = J
    hists = rng.poisson(robot_mean(J)[:, None, :], (len(J), 4, 128)).astype(np.uint32)
    store = FakeStore(small_grid, q_all, hists, order=rng.permutation(len(J)))
    from_store = ReferenceModel.from_store(store, progress=False)
    from_arrays = ReferenceModel.from_arrays(q_all, hists, grid=small_grid)
    np.testing.assert_allclose(from_store.M, from_arrays.M)
    np.testing.assert_allclose(from_store.V, from_arrays.V)
    np.testing.assert_allclose(from_store.m1_raw, hists[0].mean(axis=0))     # lowest pose index = J_1
    assert from_store.metadata["sensor_id"] == "tmf-1"
    assert from_store.metadata["firmware_version"] == "0.1.0"
    assert from_store.metadata["grid"] == small_grid.to_dict()


def test_save_load_round_trip(tmp_path, small_model):
    path = small_model.save(tmp_path / "model.npz")
    loaded = ReferenceModel.load(path)
    for name in ("J", "M", "V", "m1_raw", "j1", "n_frames"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(small_model, name))
    assert loaded.grid == small_model.grid and loaded.bins == small_model.bins
    assert loaded.metadata["sensor_id"] == "test"
    assert loaded.preprocessing == small_model.preprocessing
    q = np.array(small_model.grid.start) + 0.37 * np.array(small_model.grid.step)
    np.testing.assert_array_equal(loaded.expected(q)[0], small_model.expected(q)[0])


def test_load_refuses_other_files(tmp_path):
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(3))
    with pytest.raises(ConfigError, match="header"):
        ReferenceModel.load(bad)
    with pytest.raises(ConfigError, match="no reference model"):
        ReferenceModel.load(tmp_path / "missing.npz")


def test_subsample_keeps_every_kth_node(small_model):
    coarse = small_model.subsample(2)
    assert coarse.grid.count == (2, 3, 2)
    node = np.array(coarse.grid.start) + np.array(coarse.grid.step)
    i = small_model.grid.node_index(node[None])[0]
    np.testing.assert_allclose(coarse.expected(node)[0], small_model.M[i])
    assert small_model.subsample(1).grid == small_model.grid


def test_calibrate_computes_m1_minus_h_ref(small_model):
    rng = np.random.default_rng(3)
    frames = rng.poisson(200.0, (50, 128))
    cal = calibrate(small_model, frames, boot_counter=4)
    np.testing.assert_allclose(cal.h_calib, small_model.m1_raw - frames.mean(axis=0))
    assert cal.boot_counter == 4 and cal.n_frames == 50


def test_calibration_round_trip(tmp_path, small_model):
    from tofprox.method import Calibration

    cal = calibrate(small_model, np.ones((3, 128)), boot_counter=2, metadata={"sensor_id": "x"})
    back = Calibration.load(cal.save(tmp_path / "c.npz"))
    np.testing.assert_array_equal(back.h_calib, cal.h_calib)
    assert (back.boot_counter, back.n_frames, back.metadata) == (2, 3, {"sensor_id": "x"})


def test_bad_build_inputs_are_refused(small_grid):
    J = small_grid.nodes()
    from tofprox.method import InvalidInputError

    with pytest.raises(InvalidInputError, match=r"\(P, F, 128\)"):
        ReferenceModel.from_arrays(J, np.zeros((len(J), 128)))
    with pytest.raises(InvalidInputError, match="F >= 2"):
        ReferenceModel.from_arrays(J, np.ones((len(J), 1, 128)))
    with pytest.raises(ConfigError, match="not a node"):
        ReferenceModel.from_arrays(J + 0.01, np.random.default_rng(0).poisson(50, (len(J), 2, 128)),
                                   grid=small_grid)
