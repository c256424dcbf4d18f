# SPDX-License-Identifier: MIT
"""The evaluation output directory: refuses to overwrite, refuses a different config, round-trips."""

import numpy as np
import pytest

from tofprox.errors import ConfigError
from tofprox.evaluate.store import OutputStore


def test_new_dir_then_resume_rules(tmp_path):
    out = tmp_path / "ev"
    s = OutputStore(out, "abc", {"x": 1}, "quick", resume=False)
    s.save_chunk("tpr", 0, {"counts": np.arange(6, dtype=np.uint32).reshape(2, 3)})
    with pytest.raises(ConfigError, match="already holds an evaluation") as err:
        OutputStore(out, "abc", {"x": 1}, "quick", resume=False)
    assert "--resume" in str(err.value)
    with pytest.raises(ConfigError, match="different configuration"):
        OutputStore(out, "zzz", {"x": 2}, "quick", resume=True)
    again = OutputStore(out, "abc", {"x": 1}, "quick", resume=True)
    chunk = again.load_chunk("tpr", 0)
    assert chunk["counts"].dtype == np.uint32 and chunk["counts"][1, 2] == 5
    assert again.load_chunk("tpr", 1) is None


def test_result_roundtrip_and_no_temp_files(tmp_path):
    s = OutputStore(tmp_path, "d", {}, "full", resume=False)
    assert not s.has_result("roc")
    s.save_result("roc", {"tpr": np.float64(0.5), "n": np.int64(3)}, {"a": np.ones(3)})
    assert s.has_result("roc")
    numbers, arrays = s.load_result("roc")
    assert numbers == {"tpr": 0.5, "n": 3} and arrays["a"].sum() == 3
    assert not list(tmp_path.rglob("*.tmp"))


def test_resume_refuses_results_of_other_code(tmp_path):
    OutputStore(tmp_path, "d", {}, "full", resume=False, code="aaaa")
    with pytest.raises(ConfigError, match="other simulator/method/evaluation code"):
        OutputStore(tmp_path, "d", {}, "full", resume=True, code="bbbb")
    OutputStore(tmp_path, "d", {}, "full", resume=True, code="aaaa")


def test_damaged_manifest_is_refused_with_a_fix(tmp_path):
    (tmp_path / "manifest.json").write_text('{"digest": "ab')
    with pytest.raises(ConfigError, match="manifest.json is damaged") as err:
        OutputStore(tmp_path, "d", {}, "full", resume=True)
    assert "another --out" in err.value.hint


def test_an_interrupted_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    from tofprox.evaluate.store import atomic_write_bytes

    target = tmp_path / "results" / "roc.json"
    atomic_write_bytes(target, lambda f: f.write(b"old"))

    def killed(f):
        f.write(b"half a new fi")
        raise KeyboardInterrupt  # the user pressed Ctrl-C mid-write

    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(target, killed)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in target.parent.iterdir()) == ["roc.json"]


def test_a_result_without_its_arrays_is_not_finished(tmp_path):
    s = OutputStore(tmp_path, "d", {}, "full", resume=False)
    s.save_result("fov", {"n": 1}, {"a": np.zeros(2)})
    s.result_path("fov", ".npz").unlink()
    assert not s.has_result("fov")  # a resume recomputes it rather than reporting half of it
