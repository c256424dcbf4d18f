# SPDX-License-Identifier: MIT
"""The boot counter in EEPROM goes up on each emulated power-on: a power cycle inside one harness
run, and a new harness run on the same EEPROM file."""

from __future__ import annotations

from tofprox.protocol import GetInfo, Start


def name(m) -> str:
    return type(m).__name__


def boot_hello(dev):
    dev.send(GetInfo())
    return dev.wait_for(lambda m: name(m) == "Hello", what="HELLO")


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
