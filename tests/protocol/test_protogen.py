# SPDX-License-Identifier: MIT
"""tools/protogen.py: freshness, determinism, schema hash and spec validation."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from protocol_support import ROOT

sys.path.insert(0, str(ROOT / "tools" / "protogen"))
import spec_model  # noqa: E402

PROTOGEN = ROOT / "tools" / "protogen.py"
SPEC = ROOT / "protocol" / "spec.yaml"
SCHEMA = ROOT / "protocol" / "spec.schema.json"


def _load(raw: dict, tmp_path: Path):
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return spec_model.load_spec(path, SCHEMA)


@pytest.fixture
def raw() -> dict:
    return yaml.safe_load(SPEC.read_text(encoding="utf-8"))


def test_check_passes_on_the_committed_files():
    proc = subprocess.run([sys.executable, str(PROTOGEN), "--check"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_rendering_is_deterministic_and_dateless():
    sys.path.insert(0, str(ROOT / "tools"))
    import importlib

    protogen = importlib.import_module("protogen")
    a, b = protogen.outputs(), protogen.outputs()
    assert a == b
    for path, text in a.items():
        assert "do not edit" in text, path
        assert "2026" not in text and "2025" not in text, path


def test_banner_names_the_regeneration_command():
    for rel in ("firmware/lib/tofproto/tofproto_generated.h", "host/tofprox/protocol/_generated.py"):
        head = (ROOT / rel).read_text(encoding="utf-8")[:400]
        assert "generated from protocol/spec.yaml — do not edit; regenerate with python tools/protogen.py" in head


def test_hash_ignores_docs_but_not_content(raw, tmp_path):
    base = _load(raw, tmp_path).hash
    doc_only = copy.deepcopy(raw)
    doc_only["messages"][0]["doc"] = "reworded"
    doc_only["messages"][0]["fields"][0]["doc"] = "reworded too"
    assert _load(doc_only, tmp_path).hash == base
    renamed = copy.deepcopy(raw)
    renamed["messages"][0]["fields"][0]["name"] = "fw_version"
    assert _load(renamed, tmp_path).hash != base
    size_only = copy.deepcopy(raw)
    size_only["messages"][0]["size"] = {"fixed": 62, "max": 62}  # derived, not hashed
    assert _load(size_only, tmp_path).hash == base
    unit = copy.deepcopy(raw)
    unit["messages"][1]["fields"][3]["unit"] = "ms"
    assert _load(unit, tmp_path).hash != base


def test_committed_hash_is_the_spec_hash(raw, tmp_path):
    from tofprox.protocol import SCHEMA_HASH

    assert _load(raw, tmp_path).hash == SCHEMA_HASH
    header = (ROOT / "firmware/lib/tofproto/tofproto_generated.h").read_text(encoding="utf-8")
    assert f"kSchemaHash = 0x{SCHEMA_HASH:08X}UL" in header


def test_defaults_rendered_into_cpp():
    header = (ROOT / "firmware/lib/tofproto/tofproto_generated.h").read_text(encoding="utf-8")
    for line in ("kConfigurePeriodMsDefault = 1;", "kConfigureKiloIterationsDefault = 4000;",
                 "kConfigureFirstBinDefault = 1;", "kConfigureLastBinDefault = 80;",
                 "kConfigureChannelMaskDefault = 32;", "kConfigureI2cKhzDefault = 400;",
                 "kConfigureRangeModeDefault = RangeMode::SHORT_RANGE;"):
        assert line in header


@pytest.mark.parametrize("mutate, message", [
    (lambda r: r["messages"][1]["fields"].append(
        {"name": "extra", "type": "u8", "unit": "", "doc": "after the array"}), "must be the last field"),
    (lambda r: r["messages"][3]["fields"][0].update(enum="no_such_enum"), "unknown enum"),
    (lambda r: r.update(max_frame_len=300), "max_frame_len 300 is too small"),
    (lambda r: r["messages"][1].update(id=1), "share an id"),
    (lambda r: r["messages"][0]["fields"][0].update(type="u64"), "is not one of"),
    (lambda r: r["messages"][0].pop("doc"), "'doc' is a required property"),
    (lambda r: next(m for m in r["messages"] if m["name"] == "configure")["fields"][0].update(default=70000),
     "outside type u16"),
    (lambda r: r["messages"][2]["fields"][0].update(type="u16"), "size says fixed 82 / max 82 bytes but the fields give fixed 83"),
    (lambda r: r["messages"][0].pop("size"), "'size' is a required property"),
])
def test_invalid_specs_are_refused_with_a_reason(raw, tmp_path, mutate, message):
    mutate(raw)
    with pytest.raises(spec_model.SpecError, match=message):
        _load(raw, tmp_path)


def test_check_names_a_stale_file(tmp_path):
    # Simulate an edited generated file by pointing the generator at a copy of the tree.
    import shutil

    for rel in ("tools", "protocol", "firmware/lib/tofproto", "host/tofprox/protocol", "tests/firmware/protocol"):
        shutil.copytree(ROOT / rel, tmp_path / rel, ignore=shutil.ignore_patterns("__pycache__"))
    gen = tmp_path / "host/tofprox/protocol/_generated.py"
    gen.write_text(gen.read_text(encoding="utf-8") + "# hand edit\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, str(tmp_path / "tools" / "protogen.py"), "--check"],
                          capture_output=True, text=True)
    assert proc.returncode == 1
    assert "host/tofprox/protocol/_generated.py differs from the spec" in proc.stderr


def test_package_exports_every_generated_name():
    from tofprox import protocol
    from tofprox.protocol import _generated

    missing = set(_generated.__all__) - set(protocol.__all__)
    assert not missing, f"add {sorted(missing)} to host/tofprox/protocol/__init__.py"
    for name in protocol.__all__:
        assert hasattr(protocol, name), name
