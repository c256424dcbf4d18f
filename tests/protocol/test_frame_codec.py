# SPDX-License-Identifier: MIT
"""encode / FrameDecoder behaviour beyond the golden vectors, and the compatibility check."""

from __future__ import annotations

import logging
import zlib

import pytest
from cobs import cobs

from tofprox import protocol as p
from tofprox.errors import DeviceError
from tofprox.interfaces import SensorConfig


def hello(**over):
    fields = dict(firmware_version="0.1.0", protocol_major=p.PROTOCOL_VERSION[0],
                  protocol_minor=p.PROTOCOL_VERSION[1], schema_hash=p.SCHEMA_HASH, board="test", max_frame_len=409,
                  sensor_count=1, sensor_bootloader_version=0x29, sensor_app_version=(3, 0x20, 1, 0x10),
                  sensor_serial=1, boot_counter=1, image_size=0, image_crc=0)
    fields.update(over)
    return p.Hello(**fields)


def test_frame_layout_is_cobs_of_id_seq_payload_crc():
    ack = p.Ack(command_id=0x85, command_seq=9, seq=4)
    frame = p.encode(ack)
    assert frame.endswith(b"\x00") and frame.count(0) == 1
    raw = cobs.decode(frame[:-1])
    assert raw[:2] == bytes([p.MessageId.ACK, 4])
    assert raw[2:-4] == bytes([0x85, 9])
    assert int.from_bytes(raw[-4:], "little") == zlib.crc32(raw[:-4])


def test_readme_worked_examples():
    assert p.encode(p.Ping(seq=1)) == bytes.fromhex("07 81 01 63 8B 46 14 00")
    assert p.encode(p.Ack(command_id=0x81, command_seq=1, seq=0)) == bytes.fromhex("02 05 07 81 01 B2 B6 05 43 00")


def test_histogram_of_80_bins_frame_length():
    h = p.Histogram(sensor=0, channel=5, frame_seq=1, t_start_us=1, t_end_us=2, first_bin=1,
                    counts=tuple(range(1, 81)))
    assert len(h.pack()) == 16 + 3 * 80
    assert len(p.encode(h)) <= 264


def test_u24_counts_are_exact_up_to_the_maximum():
    counts = (0, 1, 0xFF, 0x100, 0xFFFF, 0x10000, 0xFFFFFF)
    h = p.Histogram(sensor=0, channel=1, frame_seq=0, t_start_us=0, t_end_us=0, first_bin=0, counts=counts)
    assert p.Histogram.unpack(h.pack()).counts == counts
    with pytest.raises(ValueError, match=r"HISTOGRAM.counts\[0\] = 16777216 is outside u24"):
        p.Histogram(sensor=0, channel=1, frame_seq=0, t_start_us=0, t_end_us=0, first_bin=0,
                    counts=(0x1000000,)).pack()


def test_bad_values_name_the_field():
    with pytest.raises(ValueError, match=r"ACK.command_id = 256 is outside u8"):
        p.encode(p.Ack(command_id=256, command_seq=0))
    with pytest.raises(ValueError, match=r"at most 128 fit"):
        p.encode(p.Histogram(sensor=0, channel=1, frame_seq=0, t_start_us=0, t_end_us=0, first_bin=0,
                             counts=(1,) * 129))
    with pytest.raises(ValueError, match=r"RESULT.distance_mm needs exactly 18"):
        p.encode(p.Result(sensor=0, result_number=0, temperature_c=0, valid_results=0, frame_seq=0, t_us=0,
                          sys_tick=0, ambient_light=0, photon_count=0, reference_photon_count=0,
                          distance_mm=(0,) * 17, confidence=(0,) * 18))
    with pytest.raises(ValueError, match=r"at most 16 fit"):
        p.encode(hello(board="x" * 17))
    with pytest.raises(ValueError, match=r"must be ASCII"):
        p.encode(p.Log(level=p.LogLevel.INFO, text="µs"))
    with pytest.raises(ValueError, match=r"seq = 256"):
        p.encode(p.Ping(seq=256))
    with pytest.raises(TypeError, match=r"START.frame_count must be an int"):
        p.encode(p.Start(frame_count=1.5))


def test_configure_defaults_are_the_spec_defaults_and_match_sensor_config():
    c = p.Configure()
    s = SensorConfig()
    assert (c.period_ms, c.kilo_iterations, c.spad_map, c.first_bin, c.last_bin, c.channel_mask, c.i2c_khz) == (
        s.period_ms, s.kilo_iterations, s.spad_map, s.first_bin, s.last_bin, s.channel_mask, s.i2c_khz)
    assert c.range_mode == (p.RangeMode.SHORT_RANGE if s.short_range else p.RangeMode.LONG_RANGE)
    assert c.channel_mask == 1 << 5 and (c.first_bin, c.last_bin) == (1, 80)
    assert p.LIMITS[("CONFIGURE", "first_bin")] == (0, 127)


def test_decoder_resyncs_after_garbage_without_delimiter_longer_than_a_frame():
    dec = p.FrameDecoder()
    ping = p.encode(p.Ping(seq=0))
    assert dec.feed(b"\x55" * 1000) == []
    assert dec.feed(b"\x55" * 1000 + b"\x00" + ping) == [p.Ping(seq=0)]
    assert dec.counters.oversize == 1 and dec.counters.dropped() == 1


def test_decoder_keeps_a_frame_split_over_many_feeds():
    h = p.Histogram(sensor=0, channel=5, frame_seq=1, t_start_us=1, t_end_us=2, first_bin=1, counts=(7,) * 80)
    frame = p.encode(h)
    dec = p.FrameDecoder()
    out = []
    for i in range(0, len(frame), 7):
        out += dec.feed(frame[i:i + 7])
    assert out == [h]


def test_reset_drops_a_partial_frame():
    frame = p.encode(p.Ping(seq=3))
    dec = p.FrameDecoder()
    dec.feed(frame[:4])
    dec.reset()
    assert dec.feed(frame) == [p.Ping(seq=3)]
    assert dec.counters.dropped() == 0


def test_seq_gap_is_counted_not_dropped():
    dec = p.FrameDecoder()
    got = dec.feed(p.encode(p.Ping(seq=1)) + p.encode(p.Ping(seq=2)) + p.encode(p.Ping(seq=5)))
    assert len(got) == 3 and dec.counters.seq_gap == 1


def test_decoder_with_smaller_limit_counts_oversize():
    dec = p.FrameDecoder(max_frame_len=20)
    assert dec.feed(p.encode(p.Configure())) == [p.Configure()]
    assert dec.feed(p.encode(hello())) == []
    assert dec.counters.oversize == 1


def test_check_compatible_accepts_the_same_hash():
    p.check_compatible(hello())


def test_check_compatible_names_both_hashes_and_versions():
    other = hello(schema_hash=0x12345678, protocol_major=0, protocol_minor=9)
    with pytest.raises(DeviceError) as err:
        p.check_compatible(other)
    text = str(err.value)
    assert "0x12345678" in text and f"0x{p.SCHEMA_HASH:08X}" in text
    assert "protocol 0.9" in text and f"protocol {p.PROTOCOL_VERSION[0]}.{p.PROTOCOL_VERSION[1]}" in text
    assert err.value.hint


def test_check_compatible_override_warns(caplog):
    with caplog.at_level(logging.WARNING):
        p.check_compatible(hello(schema_hash=1), allow_mismatch=True)
    assert "0x00000001" in caplog.text and "allow_mismatch" in caplog.text
