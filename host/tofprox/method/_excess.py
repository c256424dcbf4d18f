# SPDX-License-Identifier: MIT
"""Object position inside a flagged run from the excess over the expected histogram.

The paper takes the peak of h in a flagged run. When one run spans an object's return and the
robot's return it shadows (the robot peak, now lower than expected), the peak of h is the robot's.
An object adds photons, so its position is where the *excess* ``e = h - mu`` peaks:

1. a run is cut where e changes sign: bins with e > 0 are new returns, bins with e < 0 are the
   shadow of something nearer;
2. a positive part is cut again at a dip between two maxima when both maxima exceed the dip by
   more than the flagging threshold (``z_t`` standard deviations of that bin, the same ``t`` that
   flags the bins, so nothing new is tuned): two objects at different distances;
3. each positive part is one :class:`~tofprox.method.Segment`, its peak the maximum of e;
4. with ``subbin_position`` on, the object's position inside the part is refined to a fraction
   of a bin by :func:`subbin_position` (the vertex of a Gaussian through the maximum of e and its
   two neighbours), and read through the planar map fitted with the same estimator.

A run without any positive excess (only a shadow) keeps the paper's rule, the peak of h, but only
in a frame without any positive part: there the shadow is explained by the frame's new returns
(an object in front of the robot, or the L1 normalisation a bright object lowers every other
bin by) and is no object of its own.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["z_threshold", "split_run", "subbin_position", "gaussian_offset"]


def z_threshold(t: float) -> float:
    """Deviation in standard deviations at which ``exp(-z²/2) = t``: bins beyond it are flagged."""
    return math.sqrt(-2.0 * math.log(t))


def subbin_position(e, k: int) -> float:
    """Fractional bin of the return whose highest bin is ``e[k]``: the vertex of the Gaussian
    through ``e[k-1], e[k], e[k+1]`` (a parabola through their logarithms).

    A return is a pulse of a few bins' width, locally Gaussian around its maximum, so the
    3-point Gaussian vertex locates its centre between bins (exact for a Gaussian of any width
    and height). Where a neighbour is <= 0 (the logarithm is undefined, e.g. the shadow of the
    robot's return beside the object's) the parabola through the values themselves is used; at
    the ends of ``e`` the integer ``k``. The offset is clipped to +-0.5 bin: ``e[k]`` is a maximum.

    Parameters
    ----------
    e : the excess h - mu (or h) over the detection bins of one frame, any units (a list or a
        1-D array; indexing only).
    k : index into ``e`` of the segment's highest bin.

    Returns
    -------
    float: position in the index units of ``e`` (``k`` + offset), bins.
    """
    if k <= 0 or k >= len(e) - 1:
        return float(k)
    return k + gaussian_offset(float(e[k - 1]), float(e[k]), float(e[k + 1]))


def gaussian_offset(ym: float, y0: float, yp: float) -> float:
    """Offset in bins (within +-0.5) of the vertex of the Gaussian through three consecutive
    samples with ``y0`` the highest (:func:`subbin_position`, which handles the ends)."""
    if ym > 0.0 and yp > 0.0 and y0 > 0.0:
        ym, y0, yp = math.log(ym), math.log(y0), math.log(yp)
    curv = ym - 2.0 * y0 + yp
    if not curv < 0.0:                                    # flat top: no vertex to find
        return 0.0
    return min(0.5, max(-0.5, 0.5 * (ym - yp) / curv))


def split_run(e: list[float], h: list[float], s: list[float], z: float) -> tuple[list[tuple[int, int, int]], bool]:
    """``(parts, positive)``: parts of one flagged run as ``(first, last, peak)`` column offsets
    within the run; ``positive`` is False when the run is only a shadow (one part, peak of h).

    Parameters
    ----------
    e : excess h - mu per bin of the run (normalised units).
    h : processed histogram per bin of the run (for the shadow-only fallback).
    s : standard deviation per bin (sqrt of the variance used for flagging).
    z : flagging threshold in standard deviations (:func:`z_threshold`).
    """
    n = len(e)
    parts: list[tuple[int, int, int]] = []
    i = 0
    while i < n:
        if e[i] <= 0.0:
            i += 1
            continue
        j = i
        while j + 1 < n and e[j + 1] > 0.0:
            j += 1
        parts.extend(_split_dips(e, s, z, i, j))          # positive part i..j
        i = j + 1
    if not parts:
        peak = max(range(n), key=h.__getitem__)
        return [(0, n - 1, peak)], False
    return parts, True


def _split_dips(e, s, z, i: int, j: int) -> list[tuple[int, int, int]]:
    """Cut the positive part ``i..j`` at significant dips; ``(first, last, argmax e)`` each."""
    out = []
    start, best = i, i
    for k in range(i + 1, j):
        if e[k] > e[best]:
            best = k
        if e[k] <= e[k - 1] and e[k] <= e[k + 1]:         # a local minimum
            right = max(e[k + 1:j + 1])
            if min(e[best], right) - e[k] > z * s[k]:
                out.append((start, k, best))
                start, best = k + 1, k + 1
    for k in range(start, j + 1):
        if e[k] > e[best]:
            best = k
    out.append((start, j, best))
    return out


def runs_of(flags: np.ndarray, c: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rows, starts, ends)`` of the runs of >= c True columns in each row (end exclusive)."""
    n, b = flags.shape
    padded = np.zeros((n, b + 2), dtype=bool)
    padded[:, 1:-1] = flags
    edges = (padded[:, 1:] != padded[:, :-1]).ravel().nonzero()[0]
    r, col = np.divmod(edges, b + 1)
    rows, starts, ends = r[0::2], col[0::2], col[1::2]
    keep = (ends - starts) >= c
    return rows[keep], starts[keep], ends[keep]
