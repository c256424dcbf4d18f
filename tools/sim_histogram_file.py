#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Write a histogram feed for the emulated TMF8820 (firmware/simavr harness, ``--feed FILE``).

The feed format (tmf8820_emulator.h): frames of 10 lines (channel 0..9), each 128 unsigned
integers < 2^24 separated by spaces; lines starting with ``#`` are comments. The emulated chip
replays the frames in a loop, one per measurement.

Frames come from the physically based simulator (:mod:`tofprox.sim`): the UR5 at its home pose,
optionally with a foam strip on the link, all 10 channels, Poisson noise from ``--seed``::

    python tools/sim_histogram_file.py build/feed.txt --frames 8 --foam-distance 0.25
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

__all__ = ["write_feed", "render_feed", "main"]

N_CHANNELS = 10
N_BINS = 128
MAX_COUNT = (1 << 24) - 1


def write_feed(path: Path, counts: np.ndarray, comment: str = "") -> None:
    """Write ``counts`` (n_frames, 10, 128) as a feed file.

    Raises
    ------
    ValueError
        Wrong shape, or a count outside 0 .. 2^24-1 (the chip's 24-bit bins).
    """
    counts = np.asarray(counts)
    if counts.ndim != 3 or counts.shape[1:] != (N_CHANNELS, N_BINS) or counts.shape[0] < 1:
        raise ValueError(f"feed counts must have shape (n_frames>=1, {N_CHANNELS}, {N_BINS}), "
                         f"got {counts.shape}")
    if counts.min() < 0 or counts.max() > MAX_COUNT:
        raise ValueError(f"feed counts must be 0..{MAX_COUNT} (24-bit), got {counts.min()}..{counts.max()}")
    lines = [f"# tofprox emulated-TMF8820 feed: {counts.shape[0]} frames x {N_CHANNELS} channels x "
             f"{N_BINS} bins"]
    if comment:
        lines.append(f"# {comment}")
    for f, frame in enumerate(counts.astype(np.int64)):
        lines.append(f"# frame {f}")
        lines.extend(" ".join(map(str, row)) for row in frame)
    Path(path).write_text("\n".join(lines) + "\n", encoding="ascii")


def render_feed(n_frames: int, seed: int, foam_distance_m: float | None,
                kilo_iterations: int = 537) -> np.ndarray:
    """Simulated frames (n_frames, 10, 128) uint32 at the UR5 home pose.

    ``foam_distance_m``: a 4 cm foam strip on the link this far from the sensor (m), or None.
    """
    from tofprox import sim

    world = sim.SimWorld()
    objects = []
    if foam_distance_m is not None:
        obj, _ = sim.place_on_link(sim.foam_strip(0.04), distance=foam_distance_m, proximity=0.0)
        objects = [obj]
    scene = sim.SimScene(world)
    frames = scene.render(np.asarray(sim.HOME_Q, dtype=float), n_frames, np.random.default_rng(seed),
                          channels=tuple(range(N_CHANNELS)), objects=objects,
                          kilo_iterations=kilo_iterations)
    return np.minimum(frames[0], MAX_COUNT).astype(np.uint32)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path, help="feed file to write")
    ap.add_argument("--frames", type=int, default=8, help="number of frames (default 8)")
    ap.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    ap.add_argument("--foam-distance", type=float, default=None, metavar="M",
                    help="put a 4 cm foam strip on the link at this distance from the sensor (m)")
    ap.add_argument("--kilo-iterations", type=int, default=537,
                    help="integration the counts are rendered for (default 537, the chip's default)")
    args = ap.parse_args(argv)
    if args.frames < 1:
        ap.error("--frames must be >= 1")
    if args.foam_distance is not None and not 0.02 <= args.foam_distance <= 1.0:
        ap.error("--foam-distance must be 0.02 .. 1.0 m (the link's length)")
    counts = render_feed(args.frames, args.seed, args.foam_distance, args.kilo_iterations)
    write_feed(args.out, counts, comment=f"tofprox.sim home pose, seed {args.seed}, foam at "
                                         f"{args.foam_distance} m, {args.kilo_iterations} kilo-iterations")
    print(f"wrote {args.out}: {counts.shape[0]} frames, counts {counts.min()}..{counts.max()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
