# SPDX-License-Identifier: MIT
"""A simple stand-in for the TMF8820's on-chip distance algorithm (two objects per zone).

The real algorithm is closed; this model [G] reproduces the behaviour the paper relies on:
the chip reports the closest *strong* peaks only. Steps, per histogram:

1. DC = median of bins 0..9 (before the crosstalk peak); signal = counts − DC;
   σ = √counts.
2. The crosstalk region (bins < b(0) + ``xtalk_exclusion_bins``) is ignored.
3. Candidate peaks: local maxima with signal/σ ≥ ``min_snr`` and signal ≥
   ``relative_threshold`` × the strongest local maximum.
4. Object 1 = the closest candidate; object 2 = the strongest other candidate at least
   ``min_separation_bins`` away. So the chip reports "closest and strongest": with the arm
   surface near the sensor and the wrist as the big return, an object in between (or
   behind the wrist return, further attenuated by pile-up) is not reported unless it is
   the strongest return — the blind spot the paper demonstrates.
5. Distances from the parabolic sub-bin peak through b(r) (mm, 0 = none), objects sorted by
   distance; confidence = min(255, round(SNR)).

Known difference from the paper: its on-chip estimates never exceeded ≈5 cm (the nearest robot
surface dominates), while here the best of two often is the object itself (and can lie far
beyond 5 cm). The reason is the simulated geometry, not this algorithm: on the default mount
(zone's upper edge parallel to the tube, 4 cm above it) only ≈0.3 % of the detection zone's
rays hit the forearm tube, first at ≈0.3 m, so no robot surface lies within 5 cm of the
sensor and nothing near can dominate. The paper's ≈5 cm return is probably the tube surface
right below the sensor or the mount itself, seen through the zone's lower edge or through
lens flare stronger than the ``leak`` term of :class:`tofprox.sim.scene.SimScene`; the sources
give neither the mount drawing nor a near-range histogram of the setup, so it is not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tofprox.sim.pulse import ZERO_BIN, bin_to_range

__all__ = ["OnchipParams", "onchip_distances"]


@dataclass(frozen=True)
class OnchipParams:
    """Tunables of :func:`onchip_distances` (all [G])."""

    xtalk_exclusion_bins: float = 2.5
    min_snr: float = 8.0
    relative_threshold: float = 0.05
    min_separation_bins: int = 4


def _one(h: np.ndarray, p: OnchipParams) -> tuple[list[int], list[int]]:
    dc = float(np.median(h[:10]))
    sig = h - dc
    sigma = np.sqrt(np.maximum(h, 1.0))
    first = int(np.ceil(ZERO_BIN + p.xtalk_exclusion_bins))
    i = np.arange(max(first, 1), len(h) - 1)
    is_max = (sig[i] >= sig[i - 1]) & (sig[i] > sig[i + 1]) & (sig[i] / sigma[i] >= p.min_snr)
    peaks = i[is_max]
    if peaks.size == 0:
        return [0, 0], [0, 0]
    strongest = sig[peaks].max()
    peaks = peaks[sig[peaks] >= p.relative_threshold * strongest]
    chosen = [int(peaks[0])]
    others = [int(k) for k in peaks[1:] if abs(int(k) - chosen[0]) >= p.min_separation_bins]
    if others:
        chosen.append(max(others, key=lambda k: sig[k]))
    chosen.sort()
    dist, conf = [0, 0], [0, 0]
    for slot, k in enumerate(chosen):
        a, b, c = np.log(np.maximum(h[k - 1:k + 2] - dc, 1.0))
        den = a - 2 * b + c
        off = 0.5 * (a - c) / den if den < 0 else 0.0
        dist[slot] = max(int(round(1000 * float(bin_to_range(k + off)))), 0)
        conf[slot] = int(min(255, round(sig[k] / sigma[k])))
    return dist, conf


def onchip_distances(counts: np.ndarray, params: OnchipParams = OnchipParams()) -> tuple[np.ndarray, np.ndarray]:
    """On-chip style results for full 128-bin histograms.

    Parameters
    ----------
    counts:
        ``(..., 128)`` counts (noisy frames or noise-free means).

    Returns
    -------
    distance_mm:
        ``(..., 2)`` int, objects 1 and 2 (0 = none), mm.
    confidence:
        ``(..., 2)`` int 0..255.
    """
    counts = np.asarray(counts, dtype=float)
    if counts.shape[-1] < 20:
        raise ValueError(f"need full histograms (128 bins), got {counts.shape[-1]} bins")
    flat = counts.reshape(-1, counts.shape[-1])
    res = [_one(h, params) for h in flat]
    dist = np.array([r[0] for r in res], dtype=np.int64).reshape(counts.shape[:-1] + (2,))
    conf = np.array([r[1] for r in res], dtype=np.int64).reshape(counts.shape[:-1] + (2,))
    return dist, conf
