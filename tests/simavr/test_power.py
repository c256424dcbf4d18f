# SPDX-License-Identifier: MIT
"""The boot counter in EEPROM goes up on each emulated power-on: a power cycle inside one harness
run, and a new harness run on the same EEPROM file."""

from __future__ import annotations

from tofprox.protocol import GetInfo, Start


def name(m) -> str:
    return type(m).__name__


def boot_hello(dev):
    """The first HELLO after the host's GET_INFO; reads on past GET_INFO's ACK."""
    seq = dev.send(GetInfo())
    hello = dev.wait_for(lambda m: name(m) == "Hello", what="HELLO")
    dev.wait_for(lambda m: name(m) == "Ack" and m.command_seq == seq, what="GET_INFO's ACK")
    return hello


def test_boot_counter_counts_power_ons(simavr, tmp_path):
    eeprom = tmp_path / "board-eeprom.bin"
    dev = simavr(eeprom=eeprom)
    first = boot_hello(dev).boot_counter
    assert first == 1  # blank EEPROM
    assert name(dev.command(Start(frame_count=1))) == "Ack"
    dev.collect(1)

    dev.harness("power-cycle")  # board and sensor lose power; EEPROM keeps its bytes
    again = dev.wait_for(lambda m: name(m) == "Hello", what="the HELLO after the power cycle")
    assert again.boot_counter == first + 1
    assert again.sensor_app_version[0] == 3  # the image was downloaded again (cold sensor)
    logs = [m.text for m in dev.received if name(m) == "Log"]
    # the calibration stored at the first boot is reused: only one factory calibration
    assert sum("factory calibration" in t for t in logs) == 1, logs
    final = dev.close()
    assert final is not None and final["power_cycles"] == 1

    dev2 = simavr(eeprom=eeprom)  # a new run: the board is plugged in again
    assert boot_hello(dev2).boot_counter == first + 2


def test_corrupted_image_chunk_is_caught_by_the_bootloader_and_the_boot_still_succeeds(simavr, tmp_path):
    dev = simavr()
    assert boot_hello(dev).sensor_app_version[0] == 3
    assert dev.stats()["bl_checksum_errors"] == 0
    dev.harness("corrupt 1")   # the next image chunk arrives with a flipped bit
    dev.harness("power-cycle")  # cold sensor: the firmware downloads the image again
    hello = dev.wait_for(lambda m: name(m) == "Hello", what="the HELLO after the power cycle")
    stats = dev.stats()
    assert stats["bl_checksum_errors"] >= 1  # the emulated bootloader rejected the chunk ...
    assert hello.sensor_app_version[0] == 3  # ... and the firmware retried it: the app runs
    assert name(dev.command(Start(frame_count=1))) == "Ack"
    dev.collect(1)
