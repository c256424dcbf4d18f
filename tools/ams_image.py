#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Turn the TMF8820 application image that ams ships into the firmware's image header.

The image may not be redistributed, so the repository never holds it: this tool writes the
git-ignored ``firmware/lib/tmf8820_image/tmf8820_image_data.h`` that the firmware build reads.

Accepted inputs (by content, not only by extension):

- Intel HEX (``.hex``, e.g. ``tmf8x2x_application_patch.hex`` from the ams Python driver),
  data records with extended linear/segment addresses; one contiguous block;
- raw binary (``.bin``);
- a C source or header holding one byte array (``{0x12, 0x34, ...}``).

Checks: size between 44 bytes and 64 KiB, and when the ``09 12 56 34`` marker is at 0x24 (every
public image has it, tmf8820.md §5.4) the little-endian uint32 after it must equal the size.

``--synthetic`` writes a made-up image (no ams code; for CI and emulator tests): the same bytes as
``tmf8820emu::syntheticImage()`` in firmware/emulator/synthetic_image.h.

Examples
--------
    python tools/ams_image.py ~/Downloads/tmf8x2x_application_patch.hex
    python tools/ams_image.py --synthetic --size 2600
"""

from __future__ import annotations

import argparse
import re
import sys
import zlib
from pathlib import Path

__all__ = ["ImageError", "load_image", "synthetic_image", "check_image", "render_header", "main"]

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "firmware" / "lib" / "tmf8820_image" / "tmf8820_image_data.h"
MARKER = bytes([0x09, 0x12, 0x56, 0x34])
MARKER_OFFSET = 0x24
MIN_SIZE = MARKER_OFFSET + 8
MAX_SIZE = 0xFFFF  # ADDR_RAM carries 16 address bits
# Flash left for the image on the Pro Micro (28672 B) next to the current firmware code, as
# measured by tools/check.d/40-firmware-avr ("largest ams image that fits").
PROMICRO_IMAGE_BUDGET = 7500


class ImageError(Exception):
    """The input is not a usable image; the message says what is wrong and what to do."""


def synthetic_image(size: int = 2600, seed: int = 1) -> bytes:
    """Deterministic made-up image bytes (LCG), with the marker + length at 0x24.

    Parameters
    ----------
    size : int
        Image size in bytes (2600 gives 20 full 128-byte chunks and one 40-byte chunk).
    seed : int
        LCG seed (same meaning as in synthetic_image.h).
    """
    if not MIN_SIZE <= size <= MAX_SIZE:
        raise ImageError(f"synthetic size {size} outside {MIN_SIZE}..{MAX_SIZE} bytes")
    out = bytearray(size)
    x = seed & 0xFFFFFFFF
    for i in range(size):
        x = (x * 1103515245 + 12345) & 0xFFFFFFFF
        out[i] = (x >> 16) & 0xFF
    out[MARKER_OFFSET:MARKER_OFFSET + 4] = MARKER
    out[MARKER_OFFSET + 4:MARKER_OFFSET + 8] = size.to_bytes(4, "little")
    return bytes(out)


def _parse_hex(text: str, name: str) -> tuple[bytes, int]:
    chunks: dict[int, bytes] = {}
    base = 0
    for line_no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line:
            continue
        if not line.startswith(":"):
            raise ImageError(f"{name}:{line_no}: not an Intel HEX record (no ':')")
        try:
            rec = bytes.fromhex(line[1:])
        except ValueError as exc:
            raise ImageError(f"{name}:{line_no}: bad hex digits ({exc})") from None
        if len(rec) < 5 or len(rec) != rec[0] + 5:
            raise ImageError(f"{name}:{line_no}: record length does not match its byte count")
        if sum(rec) & 0xFF:
            raise ImageError(f"{name}:{line_no}: record checksum wrong; the file is damaged, download it again")
        count, addr, rtype, data = rec[0], int.from_bytes(rec[1:3], "big"), rec[3], rec[4:4 + rec[0]]
        if rtype == 0x00:
            chunks[base + addr] = data
        elif rtype == 0x01:
            break
        elif rtype == 0x02:
            base = int.from_bytes(data, "big") << 4
        elif rtype == 0x04:
            base = int.from_bytes(data, "big") << 16
        elif rtype in (0x03, 0x05):
            continue  # start address: irrelevant for a RAM patch
        else:
            raise ImageError(f"{name}:{line_no}: unknown record type {rtype:#04x}")
        del count
    if not chunks:
        raise ImageError(f"{name}: no data records")
    start = min(chunks)
    image = bytearray()
    for addr in sorted(chunks):
        if addr != start + len(image):
            raise ImageError(
                f"{name}: data is not contiguous (gap or overlap at {addr:#010x}); the firmware "
                "downloads one block from one ADDR_RAM address")
        image += chunks[addr]
    return bytes(image), start


def _parse_c_array(text: str, name: str) -> bytes:
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    best: list[int] = []
    for body in re.findall(r"\{([^{}]*)\}", text):
        tokens = [t.strip() for t in body.split(",") if t.strip()]
        try:
            values = [int(t.rstrip("uUlL"), 0) for t in tokens]
        except ValueError:
            continue
        if len(values) > len(best):
            best = values
    if not best:
        raise ImageError(f"{name}: no byte array found (expected {{0x.., 0x.., ...}})")
    if any(not 0 <= v <= 0xFF for v in best):
        raise ImageError(f"{name}: array values must be bytes (0..255)")
    return bytes(best)


def load_image(path: Path) -> tuple[bytes, int]:
    """Read an image file; return (bytes, load address)."""
    data = path.read_bytes()
    name = str(path)
    head = data[:64].lstrip()
    if head.startswith(b":"):
        return _parse_hex(data.decode("ascii", errors="replace"), name)
    if path.suffix.lower() in (".c", ".h", ".cpp", ".inc") or b"{" in data[:4096] and b"0x" in data[:4096]:
        return _parse_c_array(data.decode("utf-8", errors="replace"), name), 0x00200000
    return data, 0x00200000


def check_image(image: bytes) -> list[str]:
    """Raise ImageError if unusable; return warnings."""
    warnings: list[str] = []
    if not MIN_SIZE <= len(image) <= MAX_SIZE:
        raise ImageError(f"image is {len(image)} bytes; a TMF8820 patch is {MIN_SIZE}..{MAX_SIZE} bytes "
                         "(public ones 2.4-7.3 KB): is this the right file?")
    if image[MARKER_OFFSET:MARKER_OFFSET + 4] == MARKER:
        stated = int.from_bytes(image[MARKER_OFFSET + 4:MARKER_OFFSET + 8], "little")
        if stated != len(image):
            raise ImageError(f"image states its length as {stated} bytes at 0x28 but is {len(image)} bytes: "
                             "truncated or padded file")
    else:
        warnings.append("no 09 12 56 34 marker at 0x24 (every public image has one): check the file")
    if len(image) > PROMICRO_IMAGE_BUDGET:
        warnings.append(f"{len(image)} bytes: more than the ~{PROMICRO_IMAGE_BUDGET} B of Pro Micro flash left next to "
                        "the firmware; `pio run` will report the overflow (use a smaller patch, e.g. 2.4-2.6 KB)")
    return warnings


def render_header(image: bytes, load_address: int, source: str, synthetic: bool) -> str:
    """C++ header text with the image as a flash (PROGMEM) array."""
    rows = [", ".join(f"0x{b:02X}" for b in image[i:i + 16]) for i in range(0, len(image), 16)]
    body = ",\n  ".join(rows)
    return (
        "// Generated by tools/ams_image.py: do not edit, never commit (git-ignored).\n"
        f"// Source: {source}\n"
        f"// Size {len(image)} bytes, CRC-32 0x{zlib.crc32(image):08X}, load address 0x{load_address:08X}.\n"
        "#pragma once\n"
        "#include <stdint.h>\n\n"
        f"static const uint32_t kTmf8820ImageSize = {len(image)}u;\n"
        f"static const uint16_t kTmf8820ImageLoadAddress = 0x{load_address & 0xFFFF:04X}u;\n"
        f"static const bool kTmf8820ImageSynthetic = {'true' if synthetic else 'false'};\n"
        f"static const uint8_t kTmf8820Image[{len(image)}] TMF8820_IMAGE_PROGMEM = {{\n  {body}\n}};\n"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("input", nargs="?", type=Path, help="image file from ams (.hex, .bin or C array)")
    src.add_argument("--synthetic", action="store_true", help="write a made-up test image (CI, emulator)")
    parser.add_argument("--size", type=int, default=2600, help="synthetic image size in bytes (default 2600)")
    parser.add_argument("--seed", type=int, default=1, help="synthetic image seed (default 1)")
    parser.add_argument("-o", "--output", type=Path, default=DEFAULT_OUT, help=f"header to write (default {DEFAULT_OUT.relative_to(ROOT)})")
    args = parser.parse_args(argv)
    try:
        if args.synthetic:
            image, load, source = synthetic_image(args.size, args.seed), 0x00200000, f"synthetic (size {args.size}, seed {args.seed})"
        else:
            if not args.input.is_file():
                raise ImageError(f"{args.input}: no such file")
            image, load = load_image(args.input)
            source = args.input.name
        if load & 0xFFFF:
            raise ImageError(f"image starts at {load:#010x}; the firmware expects a load address whose low 16 bits are 0")
        for w in check_image(image):
            print(f"warning: {w}", file=sys.stderr)
    except ImageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(render_header(image, load, source, args.synthetic))
    chunks = -(-len(image) // 128)
    print(f"wrote {args.output}: {len(image)} bytes ({chunks} W_RAM chunks), CRC-32 0x{zlib.crc32(image):08X}"
          + (" [SYNTHETIC: not for a real sensor]" if args.synthetic else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
