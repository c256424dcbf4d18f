# SPDX-License-Identifier: MIT
"""`tofprox info --port <pty>` and `tofprox stream --port <pty>` against the real firmware."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from simavr_support import random_feed, write_feed


def tofprox(*args: str, timeout_s: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tofprox", *args], capture_output=True, text=True,
                          timeout=timeout_s)


def test_info_and_stream_against_the_emulated_firmware(simavr, tmp_path):
    fed = random_feed(4, seed=7)
    write_feed(tmp_path / "feed.txt", fed)
    dev = simavr(feed=tmp_path / "feed.txt", open_port=False)

    info = tofprox("info", "--port", str(dev.link))
    assert info.returncode == 0, info.stdout + info.stderr + dev.stderr_text()
    assert "board:             promicro32u4" in info.stdout
    assert "boot counter:      1" in info.stdout
    assert "compatible:        yes" in info.stdout

    stream = tofprox("stream", "--port", str(dev.link), "--count", "3", "--json")
    assert stream.returncode == 0, stream.stdout + stream.stderr + dev.stderr_text()
    frames = [json.loads(line) for line in stream.stdout.splitlines() if line.startswith("{")]
    assert len(frames) == 3
    for f in frames:
        assert f["channel"] == 5 and f["first_bin"] == 1 and len(f["counts"]) == 80
        assert f["boot_counter"] == 1
        # exactly one fed frame's channel 5, bins 1..80
        assert (fed[:, 5, 1:81] == np.asarray(f["counts"])).all(axis=1).sum() == 1
    assert [f["seq"] for f in frames] == sorted(f["seq"] for f in frames)


def test_factory_calibrate_needs_yes_then_calibrates_the_emulated_firmware(simavr, tmp_path):
    dev = simavr(eeprom=tmp_path / "eeprom.bin", open_port=False)

    refused = tofprox("factory-calibrate", "--port", str(dev.link))
    assert refused.returncode == 2, refused.stdout + refused.stderr
    assert "no object within 40 cm" in refused.stderr and "--yes" in refused.stderr
    dev.stats()  # the harness still answers; nothing was sent to the firmware
    assert dev.stats()["uart_rx"] == 0

    booted = tofprox("info", "--port", str(dev.link))  # first boot: calibrates once, stores it
    assert booted.returncode == 0, booted.stdout + booted.stderr + dev.stderr_text()
    dev.harness("calibration 500 5")  # now the sensor rejects it (e.g. a target in view)
    failed = tofprox("factory-calibrate", "--port", str(dev.link), "--yes")
    assert failed.returncode == 1, failed.stdout + failed.stderr + dev.stderr_text()
    assert "CALIBRATION_FAILED" in failed.stderr and "previous calibration stays in use" in failed.stderr

    dev.harness("calibration 500 0")
    done = tofprox("factory-calibrate", "--port", str(dev.link), "--yes")
    assert done.returncode == 0, done.stdout + done.stderr + dev.stderr_text()
    assert "factory calibration done" in done.stdout
    assert "sensor serial 12648430" in done.stdout  # 0x00C0FFEE, the emulated chip's
