# SPDX-License-Identifier: MIT
"""The Python codec against the golden vectors (the C++ doctest suite checks the same bytes)."""

from __future__ import annotations

import pytest
from cobs import cobs

from tofprox import protocol as p

from protocol_support import build, load_vectors

VECTORS = load_vectors()


def test_vectors_match_this_spec():
    assert VECTORS["schema_hash"] == f"0x{p.SCHEMA_HASH:08X}", (
        "protocol/vectors/vectors.json was made for another spec: after a deliberate spec change run "
        "python tools/protogen/make_vectors.py and python tools/protogen.py, and review the diff")
    assert VECTORS["max_frame_len"] == p.MAX_FRAME_LEN


def test_every_message_type_has_a_vector():
    covered = {v["message"] for v in VECTORS["messages"]}
    assert covered == {cls.NAME for cls in p.MESSAGES}


@pytest.mark.parametrize("vector", VECTORS["messages"], ids=lambda v: v["name"])
def test_message_vector(vector):
    msg = build(vector)
    assert msg.pack().hex() == vector["payload_hex"]
    frame = p.encode(msg)
    assert frame.hex() == vector["frame_hex"]
    assert len(frame) <= p.MAX_FRAME_LEN
    dec = p.FrameDecoder()
    assert dec.feed(frame) == [msg]
    assert dec.counters.dropped() == 0


def test_edge_case_vectors_are_present():
    by_name = {v["name"]: v for v in VECTORS["messages"]}
    assert by_name["ping_empty_payload"]["payload_hex"] == ""
    assert set(bytes.fromhex(by_name["result_all_zeros"]["payload_hex"])) == {0}
    assert len(bytes.fromhex(by_name["histogram_max_length"]["frame_hex"])) == p.MAX_FRAME_LEN
    streams = {v["name"]: v for v in VECTORS["streams"]}
    assert len(bytes.fromhex(streams["one_over_max_length"]["bytes_hex"])) == p.MAX_FRAME_LEN + 1
    cobs_cases = {v["name"]: v for v in VECTORS["cobs"]}
    assert len(bytes.fromhex(cobs_cases["run_254"]["raw_hex"])) == 254
    assert len(bytes.fromhex(cobs_cases["run_255"]["raw_hex"])) == 255


@pytest.mark.parametrize("vector", VECTORS["streams"], ids=lambda v: v["name"])
def test_stream_vector_moves_exactly_the_named_counter(vector):
    dec = p.FrameDecoder()
    got = dec.feed(bytes.fromhex(vector["bytes_hex"]))
    assert len(got) == vector["frames"]
    moved = {k: v for k, v in dec.counters.as_dict().items() if v and k not in ("frames", "seq_gap")}
    assert moved == ({vector["counter"]: 1} if vector["counter"] else {})


@pytest.mark.parametrize("vector", VECTORS["streams"], ids=lambda v: v["name"])
def test_stream_vector_byte_by_byte(vector):
    dec = p.FrameDecoder()
    got = []
    for b in bytes.fromhex(vector["bytes_hex"]):
        got += dec.feed(bytes([b]))
    assert len(got) == vector["frames"]
    moved = {k: v for k, v in dec.counters.as_dict().items() if v and k not in ("frames", "seq_gap")}
    assert moved == ({vector["counter"]: 1} if vector["counter"] else {})


@pytest.mark.parametrize("vector", VECTORS["cobs"], ids=lambda v: v["name"])
def test_cobs_vector(vector):
    raw = bytes.fromhex(vector["raw_hex"])
    assert cobs.encode(raw).hex() == vector["encoded_hex"]
    assert cobs.decode(bytes.fromhex(vector["encoded_hex"])) == raw


# -- the vectors read back by hand from the spec, without the generated codec ----------------
# The vectors are produced by the Python encoder, so comparing that encoder with them only catches
# regressions. These checks decode every vector with cobs + zlib + the spec's field list alone, so
# a layout mistake shared by the generator and its vectors is caught too.
import struct  # noqa: E402
import zlib  # noqa: E402

import yaml  # noqa: E402

from protocol_support import ROOT  # noqa: E402

SPEC = yaml.safe_load((ROOT / "protocol" / "spec.yaml").read_text(encoding="utf-8"))
_SIZE = {"u8": 1, "i8": 1, "u16": 2, "i16": 2, "u24": 3, "u32": 4, "i32": 4, "f32": 4, "char": 1}


def _read(buf: bytes, at: int, typ: str):
    n = _SIZE[typ]
    raw = buf[at:at + n]
    assert len(raw) == n, "payload ends inside a field"
    if typ == "f32":
        return struct.unpack("<f", raw)[0], at + n
    return int.from_bytes(raw, "little", signed=typ.startswith("i")), at + n


def _decode_by_spec(spec_msg: dict, payload: bytes) -> dict:
    enums = {e["name"]: {v["value"]: v["name"] for v in e["values"]} for e in SPEC["enums"]}
    out: dict = {}
    at = 0
    for f in spec_msg["fields"]:
        n = f.get("length") or (out[f["count_field"]] if "count_field" in f else None)
        if f["type"] == "char":
            raw = payload[at:at + n]
            assert len(raw) == n
            at += n
            value = raw.rstrip(b"\0").decode("ascii") if "length" in f else raw.decode("ascii")
        elif n is not None:
            if "max_length" in f:
                assert n <= f["max_length"], f"{f['name']}: {n} > max_length {f['max_length']}"
            value = []
            for _ in range(n):
                v, at = _read(payload, at, f["type"])
                value.append(v)
        else:
            value, at = _read(payload, at, f["type"])
            if "enum" in f:
                value = enums[f["enum"]][value]
        out[f["name"]] = value
    assert at == len(payload), f"{len(payload) - at} bytes left after the last field"
    return out


def test_zlib_crc32_is_the_specs_crc():
    assert SPEC["crc"]["algorithm"] == "CRC-32/ISO-HDLC"
    assert zlib.crc32(b"123456789") == SPEC["crc"]["check"]


@pytest.mark.parametrize("vector", VECTORS["messages"], ids=lambda v: v["name"])
def test_vector_decodes_by_hand_from_the_spec(vector):
    spec_msg = next(m for m in SPEC["messages"] if m["name"].upper() == vector["message"])
    frame = bytes.fromhex(vector["frame_hex"])
    assert frame[-1] == 0 and 0 not in frame[:-1]
    raw = cobs.decode(frame[:-1])
    assert raw[0] == spec_msg["id"] and raw[1] == vector["seq"]
    assert int.from_bytes(raw[-4:], "little") == zlib.crc32(raw[:-4])
    payload = raw[2:-4]
    assert payload.hex() == vector["payload_hex"]
    size = spec_msg["size"]
    assert size["fixed"] <= len(payload) <= size["max"]
    fields = _decode_by_spec(spec_msg, payload)
    counts = {f["count_field"]: f["name"] for f in spec_msg["fields"] if "count_field" in f}
    for count, array in counts.items():
        assert fields.pop(count) == len(fields[array])
    assert fields == vector["fields"]
