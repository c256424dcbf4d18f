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
