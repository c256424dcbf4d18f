#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Frame-rate budget of the real firmware, measured in EMULATED time (simavr cycles, 16 MHz).

Runs the promicro_sim ELF in the firmware/simavr harness against the emulated TMF8820, streams
``--frames`` measurements at I2C 400 kHz and again at 1 MHz (CONFIGURE i2c_khz), and prints per
frame: CPU cycles, I2C traffic and its bus time at 400 kHz / 1 MHz, serial bytes, peak stack and
free RAM (stack painting by the harness), and the frame-rate ceiling these imply beside the
sensor's ranging time for the default kilo-iterations. A benchmark, not a test: it prints figures
and compares them with the tmf8820.md §11 estimate (the baseline) in the same run.

    python tools/bench_firmware_sim.py [--elf .pio/build/promicro_sim/program.elf] [--frames 8]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "simavr"))

__all__ = ["main", "per_frame", "bus_time_s"]

F_CPU = 16_000_000
UART_BAUD = 1_000_000
RAM_BYTES = 2560
RESULT_ID = 0x03
DEFAULT_KILO_ITERATIONS = 537  # the chip's default common config page (tmf8820.md §6.3)


def bus_time_s(starts: float, stops: float, data_bytes: float, scl_hz: float) -> float:
    """Ideal I2C time: 9 clocks per address or data byte, ~1 clock per START/STOP, no gaps."""
    return ((starts + data_bytes) * 9 + starts + stops) / scl_hz


def per_frame(frames: list[dict[str, int]]) -> dict[str, float]:
    """Mean per-frame deltas between consecutive RESULT frames (harness FRAME lines)."""
    res = [f for f in frames if f["id"] == RESULT_ID]
    if len(res) < 3:
        raise RuntimeError(f"need at least 3 RESULT frames to measure, got {len(res)}")
    keys = ("cycle", "uart_tx", "i2c_starts", "i2c_stops", "i2c_bytes")
    d = {k: np.diff([f[k] for f in res]) for k in keys}
    return {k: float(v.mean()) for k, v in d.items()}


def ranging_ms(kilo_iterations: int) -> float:
    """The emulated chip's ranging time (tmf8820_emulator_app.cpp: DS Fig.28, linear), ms."""
    return (3270 + 57 * kilo_iterations) / 1000


def static_ram(elf: Path) -> int | None:
    try:
        out = subprocess.run(["avr-size", "-B", "-d", str(elf)], capture_output=True, text=True,
                             check=True).stdout.splitlines()[-1].split()
    except (OSError, subprocess.CalledProcessError, IndexError):
        return None
    return int(out[1]) + int(out[2])


def measure(elf: Path, n_frames: int) -> tuple[dict[int, dict[str, float]], dict[str, int]]:
    import simavr_support as ss
    from tofprox.protocol import Configure, GetInfo, Start

    ss.ELF = elf
    why = ss.missing_reason()
    if why:
        raise SystemExit(f"bench_firmware_sim: {why}")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        dev = ss.SimavrDevice(Path(tmp), trace_frames=True)
        try:
            dev.command(GetInfo())
            for khz in (400, 1000):
                ack = dev.command(Configure(i2c_khz=khz))
                if type(ack).__name__ != "Ack":
                    raise SystemExit(f"CONFIGURE i2c_khz={khz} refused: {ack}")
                mark = len(dev.lines.frames)
                dev.command(Start(frame_count=n_frames))
                dev.collect(n_frames, timeout_s=120)
                dev.stats()  # the harness has printed every FRAME line before answering
                results[khz] = per_frame(dev.lines.frames[mark:])
            stats = dev.stats()
        finally:
            dev.close()
    return results, stats


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", type=Path, default=ROOT / ".pio" / "build" / "promicro_sim" / "program.elf")
    ap.add_argument("--board-elf", type=Path, default=ROOT / ".pio" / "build" / "promicro" / "program.elf",
                    help="the board build, for its static RAM (stack margin on the real board)")
    ap.add_argument("--frames", type=int, default=8, help="measurements per I2C speed (>= 3)")
    args = ap.parse_args(argv)
    if args.frames < 3:
        ap.error("--frames must be >= 3")
    res, st = measure(args.elf, args.frames)

    rng_ms = ranging_ms(DEFAULT_KILO_ITERATIONS)
    print(f"firmware in the loop: {args.elf} in simavr at {F_CPU / 1e6:.0f} MHz, emulated TMF8820, "
          f"{args.frames} frames per I2C speed, default config (channel 5, bins 1-80, "
          f"{DEFAULT_KILO_ITERATIONS} kilo-iterations, period 33 ms)")
    print(f"{'per frame':40s} {'I2C 400 kHz':>14s} {'I2C 1 MHz':>14s}")
    rows = [
        ("CPU cycles (frame to frame)", lambda r: f"{r['cycle']:,.0f}"),
        ("frame period, emulated (ms)", lambda r: f"{1e3 * r['cycle'] / F_CPU:.1f}"),
        ("I2C START conditions", lambda r: f"{r['i2c_starts']:.0f}"),
        ("I2C data bytes", lambda r: f"{r['i2c_bytes']:.0f}"),
        ("I2C bytes incl. address bytes", lambda r: f"{r['i2c_bytes'] + r['i2c_starts']:.0f}"),
    ]
    for label, fmt in rows:
        print(f"{label:40s} {fmt(res[400]):>14s} {fmt(res[1000]):>14s}")
    for label, hz in (("I2C bus time at 400 kHz (ms, ideal)", 400e3), ("I2C bus time at 1 MHz (ms, ideal)", 1e6)):
        vals = [1e3 * bus_time_s(res[k]["i2c_starts"], res[k]["i2c_stops"], res[k]["i2c_bytes"], hz)
                for k in (400, 1000)]
        print(f"{label:40s} {vals[0]:>14.1f} {vals[1]:>14.1f}")
    ser = [res[k]["uart_tx"] for k in (400, 1000)]
    print(f"{'serial bytes (HISTOGRAM + RESULT)':40s} {ser[0]:>14.0f} {ser[1]:>14.0f}")
    print(f"{'serial time at 1 Mbaud (ms)':40s} {1e3 * ser[0] * 10 / UART_BAUD:>14.1f} "
          f"{1e3 * ser[1] * 10 / UART_BAUD:>14.1f}")
    fps = [F_CPU / res[k]["cycle"] for k in (400, 1000)]
    print(f"{'frame rate reached (fps)':40s} {fps[0]:>14.2f} {fps[1]:>14.2f}")

    print(f"sensor ranging time at {DEFAULT_KILO_ITERATIONS} kilo-iterations: {rng_ms:.1f} ms "
          f"(emulator model; datasheet: 550 k -> 32.2 ms) -> sensor-only ceiling {1e3 / rng_ms:.1f} fps")
    for k, hz in ((400, 400e3), (1000, 1e6)):
        r = res[k]
        bus_ms = 1e3 * bus_time_s(r["i2c_starts"], r["i2c_stops"], r["i2c_bytes"], hz)
        period_ms = 1e3 * r["cycle"] / F_CPU
        print(f"at {k} kHz: frame period {period_ms:.1f} ms = ranging {rng_ms:.1f} ms + readout/"
              f"processing {period_ms - rng_ms:.1f} ms (of which ideal bus time {bus_ms:.1f} ms incl. "
              f"INT polling while ranging); ceiling with no readout overlap {1e3 / period_ms:.2f} fps")

    # baseline: tmf8820.md §11 estimate of the I2C data per frame (30 x 135 B + 132 B result)
    est = 30 * 135 + 132
    print(f"baseline (tmf8820.md §11): ~{est} histogram+result bytes/frame, ~4.4 kB with INT "
          f"handling, ~100-110 ms at 400 kHz, ~45 ms at 1 MHz; measured "
          f"{res[400]['i2c_bytes'] + res[400]['i2c_starts']:.0f} B/frame incl. polling")

    peak, free = st["stack_peak"], st["free_ram"]
    sim_static = st["bss_end"] - 0x100
    print(f"stack (painting): peak {peak} B; free RAM never touched {free} B "
          f"(sim build static RAM {sim_static} B of {RAM_BYTES})")
    board = static_ram(args.board_elf) if args.board_elf.is_file() else None
    if board is not None:
        print(f"board build ({args.board_elf}): static RAM {board} B -> {RAM_BYTES - board} B for the "
              f"stack, margin over the measured peak {RAM_BYTES - board - peak} B")
    else:
        print(f"board build not found at {args.board_elf} (run pio run -e promicro for its margin)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
