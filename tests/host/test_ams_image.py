# SPDX-License-Identifier: MIT
"""tools/ams_image.py: Intel HEX / binary / C-array import, checks, and the generated header."""

from __future__ import annotations

import importlib.util
import zlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("ams_image", ROOT / "tools" / "ams_image.py")
ams_image = importlib.util.module_from_spec(_spec)
assert _spec.loader is not None
_spec.loader.exec_module(ams_image)


def _to_hex(data: bytes, base: int = 0x00200000) -> str:
    lines = []
    ext = (base >> 16) & 0xFFFF
    rec = bytes([2, 0, 0, 4, ext >> 8, ext & 0xFF])
    lines.append(":" + (rec + bytes([(-sum(rec)) & 0xFF])).hex().upper())
    for off in range(0, len(data), 16):
        chunk = data[off:off + 16]
        addr = (base + off) & 0xFFFF
        rec = bytes([len(chunk), addr >> 8, addr & 0xFF, 0]) + chunk
        lines.append(":" + (rec + bytes([(-sum(rec)) & 0xFF])).hex().upper())
    lines.append(":00000001FF")
    return "\n".join(lines) + "\n"


def test_synthetic_image_has_marker_length_and_known_first_bytes() -> None:
    img = ams_image.synthetic_image(2600, 1)
    assert len(img) == 2600
    assert img[0x24:0x28] == bytes([0x09, 0x12, 0x56, 0x34])
    assert int.from_bytes(img[0x28:0x2C], "little") == 2600
    # Same LCG as firmware/emulator/synthetic_image.h: x = x * 1103515245 + 12345, byte = x >> 16.
    assert img[0] == ((1 * 1103515245 + 12345) & 0xFFFFFFFF) >> 16 & 0xFF
    assert ams_image.check_image(img) == []


def test_hex_bin_and_c_array_give_the_same_bytes(tmp_path: Path) -> None:
    img = ams_image.synthetic_image(2600, 9)
    (tmp_path / "a.hex").write_text(_to_hex(img))
    (tmp_path / "a.bin").write_bytes(img)
    (tmp_path / "a.c").write_text("/* x */ const unsigned char tof_bin_image[] = {"
                                  + ", ".join(f"0x{b:02x}" for b in img) + "};\nint n = 3;\n")
    for name in ("a.hex", "a.bin", "a.c"):
        data, load = ams_image.load_image(tmp_path / name)
        assert data == img, name
        assert load == 0x00200000


def test_hex_checksum_and_gap_are_reported(tmp_path: Path) -> None:
    img = ams_image.synthetic_image(256, 2)
    text = _to_hex(img).splitlines()
    broken = text[:]
    broken[3] = broken[3][:-2] + ("00" if broken[3][-2:] != "00" else "01")
    (tmp_path / "bad.hex").write_text("\n".join(broken))
    with pytest.raises(ams_image.ImageError, match="checksum"):
        ams_image.load_image(tmp_path / "bad.hex")
    gap = text[:3] + text[4:]
    (tmp_path / "gap.hex").write_text("\n".join(gap))
    with pytest.raises(ams_image.ImageError, match="not contiguous"):
        ams_image.load_image(tmp_path / "gap.hex")


def test_length_mismatch_and_bad_size_are_refused() -> None:
    img = bytearray(ams_image.synthetic_image(2600))
    img[0x28] ^= 1
    with pytest.raises(ams_image.ImageError, match="states its length"):
        ams_image.check_image(bytes(img))
    with pytest.raises(ams_image.ImageError, match="right file"):
        ams_image.check_image(b"\x00" * 10)
    assert ams_image.check_image(b"\x01" * 3000)  # no marker: a warning, still usable


def test_main_writes_the_header(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "img.h"
    assert ams_image.main(["--synthetic", "--size", "300", "-o", str(out)]) == 0
    text = out.read_text()
    img = ams_image.synthetic_image(300)
    assert "kTmf8820ImageSize = 300u;" in text
    assert "kTmf8820ImageSynthetic = true;" in text
    assert f"0x{zlib.crc32(img):08X}" in text
    assert "TMF8820_IMAGE_PROGMEM" in text
    assert ams_image.main([str(tmp_path / "missing.hex"), "-o", str(out)]) == 1
    assert "no such file" in capsys.readouterr().err
