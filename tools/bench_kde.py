#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Batched KDE-mode speed: kde_mode_sorted (batch) vs kde_mode_1d (the one-frame search) row by row, one run.

Rows are the 80-bin windows (bins 1..80) of tools/bench_method.py's frames: Poisson ambient 120,
a 6e4-count robot peak near bin 24, a 2e4-count object in a quarter of them. One core (BLAS /
OpenMP threads pinned to 1); each figure is the best of --repeat passes (the machine may be
shared; the passes of both are interleaved). The batch path is timed including its np.sort of
the rows; the one-frame search sorts each row itself. Usage:
    .venv/bin/python tools/bench_kde.py [--rows 20000] [--repeat 5] [--seed 0]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

import numpy as np  # noqa: E402

from bench_method import interleaved_best, make_frames  # noqa: E402  (tools/, beside this script)
from tofprox.method._kde_batch import kde_mode_sorted  # noqa: E402
from tofprox.method._kde_single import kde_mode_1d  # noqa: E402
from tofprox.method._preprocess import kde_density  # noqa: E402

SIGMA = 5.0


def make_windows(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 80) window counts (bins 1..80) of bench_method.make_frames."""
    return make_frames(rng, n)[0][:, 1:81]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    w = make_windows(np.random.default_rng(args.seed), args.rows)
    kde_mode_sorted(np.sort(w[:1000], axis=1), SIGMA)                  # warm-up
    one_by_one = [(row, SIGMA) for row in w[:2000]]
    best = interleaved_best({"sort": (lambda: np.sort(w, axis=1), [()]),
                             "single": (kde_mode_1d, one_by_one),
                             "batch": (lambda: kde_mode_sorted(np.sort(w, axis=1), SIGMA), [()])},
                            args.repeat)
    n = len(w)
    t_sort, t_single, t_batch = best["sort"] / n, best["single"], best["batch"] / n
    single = np.array([kde_mode_1d(row, SIGMA) for row in w])
    batch = kde_mode_sorted(np.sort(w, axis=1), SIGMA)
    rel = kde_density(batch[:, None], w, SIGMA)[:, 0] / kde_density(single[:, None], w, SIGMA)[:, 0] - 1.0
    print(f"{n} rows x 80 values, sigma {SIGMA}, best of {args.repeat}, one core")
    print(f"one-frame search kde_mode_1d, per row       {t_single * 1e6:8.2f} µs/row (first 2,000 rows)")
    print(f"batch np.sort + kde_mode_sorted             {t_batch * 1e6:8.2f} µs/row  "
          f"(np.sort alone {t_sort * 1e6:.2f})  speed-up {t_single / t_batch:.1f}x")
    print(f"f(batch)/f(one-frame) - 1: min {rel.min():.2e}, max {rel.max():.2e} "
          f"(negative = batch lower; criterion >= -1e-6)")
    print(f"target <= 3 µs/row: {t_batch * 1e6 <= 3.0}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
