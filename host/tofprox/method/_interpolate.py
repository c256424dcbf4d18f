# SPDX-License-Identifier: MIT
"""Barycentric interpolation of per-pose statistics over joint space.

Every interpolator answers ``locate(q) -> (vertices, weights, inside)`` for a batch of joint
states: the (N, k) row indices of the samples to blend, their (N, k) weights (>= 0, summing to 1)
and an (N,) mask of queries inside the sampled range. Blending is then
``sum_k weights[:, k] * values[vertices[:, k]]`` for any per-pose array (means, variances).
Queries outside the sampled range are flagged, never extrapolated; their vertices/weights are
valid indices with meaningless weights and must not be used.

* :class:`KuhnInterpolator` - regular grid, Kuhn (Freudenthal) simplex of the grid cell
  (sensor-model.md §10): O(n log n) per query, no search. Exact at nodes and on affine fields.
* :class:`DelaunayInterpolator` - scattered samples, scipy.spatial.Delaunay with "QJ" (joggled,
  so cospherical grid points give no zero-volume simplices).
* :class:`NearestInterpolator` - nearest sample (scipy.spatial.cKDTree), weight 1.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from tofprox.errors import ConfigError

__all__ = ["GridSpec", "KuhnInterpolator", "DelaunayInterpolator", "NearestInterpolator",
           "blend", "blend_into"]

#: Tolerance (rad) by which a query may exceed the sampled range and still count as inside.
RANGE_TOL_RAD = 1e-9


@dataclass(frozen=True)
class GridSpec:
    """A regular grid over some joints: node k on axis a is ``start[a] + k * step[a]`` (rad).

    Poses are ordered C-style (the last joint varies fastest): flat index
    ``sum_a k_a * prod(count[a+1:])``.
    """

    joints: tuple[int, ...]
    start: tuple[float, ...]
    step: tuple[float, ...]
    count: tuple[int, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(int(j) for j in self.joints))
        object.__setattr__(self, "start", tuple(float(s) for s in self.start))
        object.__setattr__(self, "step", tuple(float(s) for s in self.step))
        object.__setattr__(self, "count", tuple(int(c) for c in self.count))
        d = len(self.joints)
        if d == 0 or not len(self.start) == len(self.step) == len(self.count) == d:
            raise ConfigError(f"grid spec needs joints, start, step and count of equal length >= 1, got {self}")
        if any(s <= 0 for s in self.step) or any(c < 2 for c in self.count):
            raise ConfigError(f"grid steps must be > 0 rad and counts >= 2 per joint, got {self}",
                              "sample at least two values of every joint in the model")

    @classmethod
    def from_dict(cls, spec: dict) -> GridSpec:
        """From the capture-store form ``{"joints", "start", "step", "count"}``."""
        try:
            return cls(spec["joints"], spec["start"], spec["step"], spec["count"])
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"grid spec {spec!r} lacks joints/start/step/count ({exc})") from exc

    def to_dict(self) -> dict:
        return {"joints": list(self.joints), "start": list(self.start), "step": list(self.step),
                "count": list(self.count)}

    @property
    def n_poses(self) -> int:
        return math.prod(self.count)

    @property
    def stop(self) -> tuple[float, ...]:
        """Last node per axis, rad."""
        return tuple(s + (c - 1) * h for s, h, c in zip(self.start, self.step, self.count))

    def nodes(self) -> np.ndarray:
        """All ``(n_poses, d)`` node coordinates in flat-index order."""
        axes = [s + h * np.arange(c) for s, h, c in zip(self.start, self.step, self.count)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))

    def node_index(self, J: np.ndarray, tol: float = 1e-6) -> np.ndarray:
        """Flat index of each row of J (P, d), which must lie on the grid within ``tol`` steps.

        Raises
        ------
        ConfigError
            If a row is off the grid or outside it.
        """
        u = (np.asarray(J, dtype=np.float64) - np.array(self.start)) / np.array(self.step)
        k = np.rint(u)
        bad = (np.abs(u - k) > tol).any(axis=1) | (k < 0).any(axis=1) | (k > np.array(self.count) - 1).any(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(f"joint state {J[i].tolist()} (row {i}) is not a node of the grid {self.to_dict()}",
                              "build a scattered model (grid=None) or fix the sweep spec")
        return np.ravel_multi_index(k.astype(np.intp).T, self.count)

    def subsample(self, k: int) -> tuple[GridSpec, np.ndarray]:
        """Every k-th node per axis: ``(coarser grid, flat indices of its nodes in this grid)``."""
        if int(k) != k or k < 1:
            raise ConfigError(f"subsample factor must be an integer >= 1, got {k}")
        count = tuple((c - 1) // k + 1 for c in self.count)
        if any(c < 2 for c in count):
            raise ConfigError(f"subsampling {self.count} by {k} leaves fewer than 2 nodes on an axis")
        axes = [np.arange(c) * k for c in count]
        idx = np.stack(np.meshgrid(*axes, indexing="ij"), axis=0).reshape(len(count), -1)
        flat = np.ravel_multi_index(tuple(idx), self.count)
        coarse = GridSpec(self.joints, self.start, tuple(h * k for h in self.step), count)
        return coarse, flat

    @classmethod
    def infer(cls, J: np.ndarray, joints: tuple[int, ...], rel_tol: float = 1e-6) -> GridSpec | None:
        """The full regular grid the rows of J form (in any order), or None if they form none."""
        J = np.asarray(J, dtype=np.float64)
        start, step, count = [], [], []
        for a in range(J.shape[1]):
            vals = np.unique(J[:, a])
            if len(vals) < 2:
                return None
            diffs = np.diff(vals)
            h = float(diffs.mean())
            if np.abs(diffs - h).max() > rel_tol * max(1.0, abs(h)) * 1e3:
                return None
            start.append(float(vals[0]))
            step.append(h)
            count.append(len(vals))
        spec = cls(joints, start, step, count)
        if spec.n_poses != len(J):
            return None
        return spec


#: Bytes of gathered rows per block in :func:`blend` (keeps the temporaries in L2 cache).
_BLEND_BLOCK_BYTES = 512 * 1024


def blend(values: np.ndarray, vertices: np.ndarray, weights: np.ndarray,
          out: np.ndarray | None = None) -> np.ndarray:
    """``(N, b)`` barycentric blend ``sum_k weights[:, k] * values[vertices[:, k]]``.

    Parameters
    ----------
    values : (P, b) per-pose statistics (any float units; several statistics can share one call
        as side-by-side columns, e.g. ``[M, V]``).
    vertices, weights : (N, k) row indices into ``values`` and their weights (from ``locate``).
    out : optional (N, b) float64 array to write into.

    Notes
    -----
    The same arithmetic as ``np.einsum("nk,nkb->nb", weights, values[vertices])``, in blocks of
    rows whose gather stays in cache (one unbuffered ``np.take`` per block) instead of one
    (N, k, b) gather of the whole batch.

    Raises
    ------
    IndexError
        If a vertex index is outside ``values`` (``locate`` never gives one).
    """
    values = np.asarray(values)
    n, k = vertices.shape
    if out is None:
        out = np.empty((n,) + values.shape[1:], dtype=np.result_type(values, weights))
    if n and not 0 <= vertices.min() <= vertices.max() < len(values):
        raise IndexError(f"blend: vertex indices span [{vertices.min()}, {vertices.max()}] but there "
                         f"are {len(values)} poses")
    block = max(1, _BLEND_BLOCK_BYTES // max(1, k * out[:1].nbytes))
    work = np.empty((min(block, n) * k,) + values.shape[1:], dtype=values.dtype)
    for r0 in range(0, n, block):
        r1 = min(n, r0 + block)
        blend_into(values, vertices[r0:r1], weights[r0:r1], out[r0:r1], work)
    return out


def blend_into(values: np.ndarray, vertices: np.ndarray, weights: np.ndarray, out: np.ndarray,
               work: np.ndarray) -> np.ndarray:
    """:func:`blend` of one block of n rows into ``out``, gathering into ``work``.

    ``work`` is scratch of at least ``n * k`` rows shaped like ``values``' rows. Indices are not
    checked (the caller guarantees ``0 <= vertices < len(values)``): the gather uses
    ``mode="clip"``, which numpy does not buffer.
    """
    n, k = vertices.shape
    gathered = work[:n * k]
    np.take(values, vertices.reshape(-1), axis=0, out=gathered, mode="clip")
    return np.einsum("nk,nk...->n...", weights, gathered.reshape((n, k) + values.shape[1:]), out=out)


class KuhnInterpolator:
    """Kuhn (Freudenthal) simplicial interpolation on a :class:`GridSpec` (sensor-model.md §10).

    Each grid cell is split into d! simplices along its main diagonal; a query's simplex follows
    from sorting its fractional cell coordinates (no search).
    """

    method = "kuhn"

    def __init__(self, grid: GridSpec) -> None:
        self.grid = grid
        self._start = np.array(grid.start)
        self._inv_step = 1.0 / np.array(grid.step)
        self._upper = np.array(grid.count, dtype=np.float64) - 1.0
        self._max_base = np.array(grid.count) - 2
        c = np.array(grid.count)
        self._strides = np.array([int(np.prod(c[a + 1:])) for a in range(len(c))], dtype=np.intp)
        self._tol = RANGE_TOL_RAD * self._inv_step
        self._lo, self._hi = -self._tol, self._upper + self._tol      # inside range of u, cell units
        # Per axis, as Python numbers for locate_one: (start, 1/step, lowest u, highest u,
        # highest cell base, flat-index stride).
        self._axes = tuple(zip(self._start.tolist(), self._inv_step.tolist(), (-self._tol).tolist(),
                               (self._upper + self._tol).tolist(), self._max_base.tolist(),
                               self._strides.tolist()))

    def locate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vertices (N, d+1), weights (N, d+1) and inside mask (N,) for joint states q (N, d), rad."""
        u = (q - self._start) * self._inv_step
        ok = (u >= self._lo) & (u <= self._hi)
        inside = ok[:, 0].copy()
        for a in range(1, ok.shape[1]):           # column by column: .all(axis=1) is slow on short rows
            inside &= ok[:, a]
        cell = np.floor(u)                         # clipped to a valid cell (the last cell at the top edge)
        np.maximum(cell, 0.0, out=cell)
        np.minimum(cell, self._max_base, out=cell)
        base = cell.astype(np.intp)
        frac = np.subtract(u, cell, out=u)
        np.maximum(frac, 0.0, out=frac)
        np.minimum(frac, 1.0, out=frac)
        order = np.argsort(-frac, axis=1, kind="stable")
        f_sorted = np.take_along_axis(frac, order, axis=1)
        n = q.shape[0]
        weights = np.empty((n, f_sorted.shape[1] + 1))
        weights[:, 0] = 1.0 - f_sorted[:, 0]
        weights[:, 1:-1] = f_sorted[:, :-1] - f_sorted[:, 1:]
        weights[:, -1] = f_sorted[:, -1]
        vertices = np.empty((n, f_sorted.shape[1] + 1), dtype=np.intp)
        vertices[:, 0] = base @ self._strides
        vertices[:, 1:] = vertices[:, :1] + np.cumsum(self._strides[order], axis=1)
        return vertices, weights, inside

    def locate_one(self, q) -> tuple[list[int], np.ndarray] | None:
        """:meth:`locate` for one joint state (d,) in plain Python (single-frame fast path).

        ``q`` is any sequence of d angles in rad. Returns ``(vertices, weights)`` (the same
        numbers as :meth:`locate`), or None if q lies outside the grid.
        """
        axes = self._axes
        if len(q) != len(axes):
            raise ValueError(f"locate_one needs {len(axes)} joint angles, got {len(q)}")
        if len(axes) == 3:
            # The usual model (3 joints): the loop below written out, without its tuples and sort
            # (a 3-element sorting network); same numbers, ~2 us less per detected frame.
            (s0, i0, lo0, hi0, m0, k0), (s1, i1, lo1, hi1, m1, k1), (s2, i2, lo2, hi2, m2, k2) = axes
            q0, q1, q2 = q
            u0 = (q0 - s0) * i0
            u1 = (q1 - s1) * i1
            u2 = (q2 - s2) * i2
            if not (lo0 <= u0 <= hi0 and lo1 <= u1 <= hi1 and lo2 <= u2 <= hi2):
                return None
            # Cell base: floor(u) clipped to [0, max_base]. u > -1 here, so int() (truncation) gives
            # floor(u) for u >= 0 and 0, the clipped floor, for u < 0.
            b0, b1, b2 = int(u0), int(u1), int(u2)
            if b0 > m0:
                b0 = m0
            if b1 > m1:
                b1 = m1
            if b2 > m2:
                b2 = m2
            f0, f1, f2 = u0 - b0, u1 - b1, u2 - b2        # fractions, clipped to [0, 1]
            if not 0.0 <= f0 <= 1.0:
                f0 = 0.0 if f0 < 0.0 else 1.0
            if not 0.0 <= f1 <= 1.0:
                f1 = 0.0 if f1 < 0.0 else 1.0
            if not 0.0 <= f2 <= 1.0:
                f2 = 0.0 if f2 < 0.0 else 1.0
            vertex = b0 * k0 + b1 * k1 + b2 * k2
            # Axes by decreasing fraction, ties in axis order: (stride, fraction) of the 1st, 2nd, 3rd.
            if f0 >= f1:
                if f1 >= f2:
                    ka, kb, kc, fa, fb, fc = k0, k1, k2, f0, f1, f2
                elif f0 >= f2:
                    ka, kb, kc, fa, fb, fc = k0, k2, k1, f0, f2, f1
                else:
                    ka, kb, kc, fa, fb, fc = k2, k0, k1, f2, f0, f1
            elif f0 >= f2:
                ka, kb, kc, fa, fb, fc = k1, k0, k2, f1, f0, f2
            elif f1 >= f2:
                ka, kb, kc, fa, fb, fc = k1, k2, k0, f1, f2, f0
            else:
                ka, kb, kc, fa, fb, fc = k2, k1, k0, f2, f1, f0
            va = vertex + ka
            vb = va + kb
            return [vertex, va, vb, vb + kc], np.array((1.0 - fa, fa - fb, fb - fc, fc))
        floor = math.floor
        keyed = []                                # (fraction, -axis, stride) per axis
        vertex = 0
        for a, (qa, (start, inv_step, lo, hi, max_base, stride)) in enumerate(zip(q, axes)):
            u = (qa - start) * inv_step
            if not lo <= u <= hi:
                return None
            base = floor(u)                       # clipped to a valid cell, as in locate()
            if base < 0:
                base = 0
            elif base > max_base:
                base = max_base
            f = u - base
            keyed.append((0.0 if f < 0.0 else (1.0 if f > 1.0 else f), -a, stride))
            vertex += base * stride
        # Largest fraction first; ties in axis order (as argsort(-frac, kind="stable")).
        keyed.sort(reverse=True)
        vertices = [vertex]
        weights = []
        prev = 1.0
        for f, _, stride in keyed:
            weights.append(prev - f)
            prev = f
            vertex += stride
            vertices.append(vertex)
        weights.append(prev)
        return vertices, np.array(weights)

    def simplices(self) -> np.ndarray:
        """All Kuhn simplices of the grid as (n_cells * d!, d+1) flat vertex indices (for tests)."""
        d = len(self.grid.count)
        cells = np.stack(np.meshgrid(*[np.arange(c - 1) for c in self.grid.count], indexing="ij"),
                         axis=-1).reshape(-1, d)
        base = cells @ self._strides
        out = []
        for perm in itertools.permutations(range(d)):
            steps = np.concatenate([[0], np.cumsum(self._strides[list(perm)])])
            out.append(base[:, None] + steps[None, :])
        return np.concatenate(out, axis=0)


class DelaunayInterpolator:
    """Barycentric interpolation on a Delaunay triangulation of scattered samples J (P, d)."""

    method = "delaunay"

    def __init__(self, J: np.ndarray, qhull_options: str | None = "QJ") -> None:
        J = np.asarray(J, dtype=np.float64)
        if J.shape[1] == 1:
            raise ConfigError("Delaunay interpolation needs >= 2 joints; use a 1-joint grid (kuhn)")
        self.triangulation = Delaunay(J, qhull_options=qhull_options)

    def locate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tri = self.triangulation
        simplex = tri.find_simplex(q)
        inside = simplex >= 0
        s = np.where(inside, simplex, 0)
        T = tri.transform[s]                        # (N, d+1, d): inverse affine map + offset
        b = np.einsum("nij,nj->ni", T[:, :-1, :], q - T[:, -1, :])
        weights = np.concatenate([b, 1.0 - b.sum(axis=1, keepdims=True)], axis=1)
        weights = np.clip(weights, 0.0, None)      # round-off below 0 inside the simplex
        weights /= weights.sum(axis=1, keepdims=True)
        return tri.simplices[s], weights, inside


class NearestInterpolator:
    """The nearest sample (Euclidean in rad), with the range check of the grid or the hull."""

    method = "nearest"

    def __init__(self, J: np.ndarray, grid: GridSpec | None = None) -> None:
        J = np.asarray(J, dtype=np.float64)
        self._tree = cKDTree(J)
        self._range = KuhnInterpolator(grid) if grid is not None else DelaunayInterpolator(J)

    def locate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, inside = self._inside(q)
        _, idx = self._tree.query(q)
        return idx[:, None].astype(np.intp), np.ones((len(q), 1)), inside

    def _inside(self, q):
        return None, self._range.locate(q)[2]
