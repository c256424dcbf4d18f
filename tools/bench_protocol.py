#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Benchmark the host protocol codec and the C++ round trip over a pseudo-terminal.

Prints frames/s of ``encode`` and ``FrameDecoder.feed`` for 80-bin HISTOGRAMs next to a baseline
measured in the same run (the bare ``cobs`` + ``zlib.crc32`` work on the same bytes, i.e. the
floor any Python codec pays), and the latency of a Python → C++ echo → Python round trip.
Needs build/tests-firmware/bin/echo_device (``make -C tests/firmware``).

Usage: ``python tools/bench_protocol.py [--frames N]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
import tty
import zlib
from pathlib import Path

from cobs import cobs

from tofprox import protocol as p
from tofprox.link import SerialLink

ROOT = Path(__file__).resolve().parent.parent
ECHO = ROOT / "build" / "tests-firmware" / "bin" / "echo_device"


def _rate(fn, n: int) -> float:
    t0 = time.perf_counter()
    fn()
    return n / (time.perf_counter() - t0)


def codec(n: int) -> None:
    msgs = [p.Histogram(sensor=0, channel=5, frame_seq=i, t_start_us=i * 33_000, t_end_us=i * 33_000 + 30_000,
                        first_bin=1, counts=tuple((i * 7 + b * 131) % 0xFFFFFF for b in range(80)), seq=i & 0xFF)
            for i in range(n)]
    frames: list[bytes] = []
    enc = _rate(lambda: frames.extend(p.encode(m) for m in msgs), n)
    stream = b"".join(frames)
    bodies = [bytes((2, m.seq)) + m.pack() for m in msgs]
    base_enc = _rate(lambda: [cobs.encode(b + zlib.crc32(b).to_bytes(4, "little")) for b in bodies], n)
    dec = p.FrameDecoder()
    out: list = []
    dec_rate = _rate(lambda: out.extend(dec.feed(stream)), n)
    assert len(out) == n
    base_dec = _rate(lambda: [zlib.crc32(cobs.decode(f[:-1])[:-4]) for f in frames], n)
    print(f"HISTOGRAM (80 bins) frame: {len(frames[0])} bytes on the wire; max frame {p.MAX_FRAME_LEN} bytes")
    print(f"encode : {enc:10.0f} frames/s   baseline cobs+crc32 only: {base_enc:10.0f} frames/s "
          f"(ratio {enc / base_enc:.2f})")
    print(f"decode : {dec_rate:10.0f} frames/s   baseline cobs+crc32 only: {base_dec:10.0f} frames/s "
          f"(ratio {dec_rate / base_dec:.2f})")


def round_trip(n: int) -> None:
    if not ECHO.exists():
        print(f"round trip: skipped, {ECHO} missing (run make -C tests/firmware)")
        return
    master, slave = os.openpty()
    tty.setraw(slave)
    proc = subprocess.Popen([str(ECHO)], stdin=master, stdout=master, stderr=subprocess.DEVNULL)
    os.close(master)
    link = SerialLink(os.ttyname(slave), read_timeout_s=0.01, reconnect=False).open()
    h = p.Histogram(sensor=0, channel=5, frame_seq=1, t_start_us=0, t_end_us=1, first_bin=1,
                    counts=tuple(range(1000, 1080)))
    lat = []
    for _ in range(n):
        t0 = time.perf_counter()
        sent = link.send(h)
        got = link.receive(timeout_s=5.0)
        lat.append(time.perf_counter() - t0)
        assert got == sent
    # Windows of 20 frames in flight (a pty buffers some tens of KB per direction).
    t0 = time.perf_counter()
    for _ in range(n // 20):
        sent_all = [link.send(h) for _ in range(20)]
        got_all = [link.receive(timeout_s=5.0) for _ in range(20)]
        assert got_all == sent_all
    burst = 20 * (n // 20) / (time.perf_counter() - t0)
    link.close()
    os.close(slave)
    proc.wait(timeout=10)
    lat_ms = sorted(x * 1e3 for x in lat)
    print(f"pty round trip Python -> C++ echo -> Python, 80-bin HISTOGRAM: median {statistics.median(lat_ms):.3f} ms, "
          f"p95 {lat_ms[int(0.95 * len(lat_ms)) - 1]:.3f} ms over {n}; windowed {burst:.0f} frames/s")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5000)
    args = parser.parse_args()
    codec(args.frames)
    round_trip(min(args.frames, 500))
    return 0


if __name__ == "__main__":
    sys.exit(main())
