#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Batched KDE-mode speed: the robust search (old, _kde_robust) vs _kde_batch.kde_mode_sorted (new), one run.

Rows are the 80-bin windows (bins 1..80) of tools/bench_method.py's frames: Poisson ambient 120,
a 6e4-count robot peak near bin 24, a 2e4-count object in a quarter of them. One core (BLAS /
OpenMP threads pinned to 1); each figure is the best of --repeat passes (the machine may be
shared; the passes of old and new are interleaved). The new path is timed including its np.sort
of the rows. Usage:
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
from tofprox.method._kde_robust import mode_sorted  # noqa: E402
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
    best = interleaved_best({"sort": (lambda: np.sort(w, axis=1), [()]),
                             "old": (lambda: mode_sorted(np.sort(w, axis=1), SIGMA), [()]),
                             "new": (lambda: kde_mode_sorted(np.sort(w, axis=1), SIGMA), [()])},
                            args.repeat)
    t_sort, t_old, t_new = best["sort"], best["old"], best["new"]
    old = mode_sorted(np.sort(w, axis=1), SIGMA)
    new = kde_mode_sorted(np.sort(w, axis=1), SIGMA)
    f_old = kde_density(old[:, None], w, SIGMA)[:, 0]
    f_new = kde_density(new[:, None], w, SIGMA)[:, 0]
    rel = f_new / f_old - 1.0
    n = len(w)
    print(f"{n} rows x 80 values, sigma {SIGMA}, best of {args.repeat}, one core")
    print(f"old np.sort + _kde_robust.mode_sorted {t_old / n * 1e6:8.2f} µs/row")
    print(f"new np.sort + kde_mode_sorted        {t_new / n * 1e6:8.2f} µs/row  "
          f"(np.sort alone {t_sort / n * 1e6:.2f})  speed-up {t_old / t_new:.1f}x")
    print(f"f(new)/f(old) - 1: min {rel.min():.2e}, max {rel.max():.2e} "
          f"(negative = new lower; criterion >= -1e-6)")
    print(f"target <= 3 µs/row: {t_new / n * 1e6 <= 3.0}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
