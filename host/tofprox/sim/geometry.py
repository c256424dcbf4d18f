# SPDX-License-Identifier: MIT
"""Analytic, vectorised ray intersection with the scene primitives.

Every primitive lives in its own local frame (a 4×4 pose relative to its parent link or
the world). ``intersect(o, d)`` takes ray origins and unit directions already expressed in
that local frame, broadcastable to ``(..., 3)``, and returns the hit distance ``t`` (m,
``inf`` on a miss), the outward unit normal and a unit tangent (the Ward "x" direction,
e.g. along a tube's axis). Only hits with ``t > T_MIN`` count; ray origins are assumed to
lie outside the solids.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["T_MIN", "Hit", "Sphere", "Cylinder", "Capsule", "Disk", "Box", "Mesh"]

#: Smallest accepted hit distance (m): rejects self-hits of secondary rays.
T_MIN = 1e-6


@dataclass
class Hit:
    """Intersection results, each broadcast to the ray batch shape ``S``.

    Attributes
    ----------
    t:
        ``S`` hit distance in m (``inf`` where the ray misses).
    normal:
        ``S + (3,)`` outward unit normal in the primitive's local frame.
    tangent:
        ``S + (3,)`` unit tangent (anisotropy direction) in the local frame.
    """

    t: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray

    @staticmethod
    def closest(a: "Hit", b: "Hit") -> "Hit":
        """Per ray, the nearer of two hits (same local frame)."""
        take_b = b.t < a.t
        return Hit(np.where(take_b, b.t, a.t),
                   np.where(take_b[..., None], b.normal, a.normal),
                   np.where(take_b[..., None], b.tangent, a.tangent))


def _miss_like(o: np.ndarray, d: np.ndarray) -> Hit:
    shape = np.broadcast_shapes(o.shape, d.shape)
    return Hit(np.full(shape[:-1], np.inf), np.zeros(shape), np.zeros(shape))


def _any_perpendicular(n: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit vector in ``n`` (..., 3)."""
    helper = np.where(np.abs(n[..., 2:3]) < 0.9, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
    t = np.cross(helper, n)
    return t / np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), 1e-300)


def _sphere_hit(o, d, centre, radius):
    """Nearest front hit of rays with a sphere; returns (t, normal)."""
    oc = o - centre
    b = np.sum(oc * d, axis=-1)
    c = np.sum(oc * oc, axis=-1) - radius * radius
    disc = b * b - c
    sq = np.sqrt(np.maximum(disc, 0.0))
    t = -b - sq
    t = np.where(t > T_MIN, t, -b + sq)
    t = np.where((disc >= 0) & (t > T_MIN), t, np.inf)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    return t, (p - centre) / radius


@dataclass(frozen=True)
class Sphere:
    """Sphere of ``radius`` m about the local origin."""

    radius: float

    def intersect(self, o: np.ndarray, d: np.ndarray) -> Hit:
        t, n = _sphere_hit(o, d, np.zeros(3), self.radius)
        return Hit(t, n, _any_perpendicular(n))


def _tube_hit(o, d, radius, z0, z1):
    """Hits with the lateral surface of a z-axis cylinder restricted to z0 ≤ z ≤ z1."""
    a = d[..., 0] ** 2 + d[..., 1] ** 2
    b = o[..., 0] * d[..., 0] + o[..., 1] * d[..., 1]
    c = o[..., 0] ** 2 + o[..., 1] ** 2 - radius * radius
    a_safe = np.where(a > 1e-12, a, 1.0)
    disc = b * b - a * c
    sq = np.sqrt(np.maximum(disc, 0.0))
    t_best = np.full(np.broadcast_shapes(a.shape, c.shape), np.inf)
    for t in ((-b + sq) / a_safe, (-b - sq) / a_safe):  # far first, near overwrites
        z = o[..., 2] + t * d[..., 2]
        ok = (disc >= 0) & (a > 1e-12) & (t > T_MIN) & (z >= z0) & (z <= z1)
        t_best = np.where(ok & (t < t_best), t, t_best)
    p = o + np.where(np.isfinite(t_best), t_best, 0.0)[..., None] * d
    n = np.stack([p[..., 0], p[..., 1], np.zeros_like(p[..., 0])], axis=-1) / radius
    return t_best, n


def _disk_hit(o, d, z, radius, facing):
    """Hits with the disk at height ``z`` (normal ``facing`` = ±1 along z)."""
    dz = d[..., 2]
    dz_safe = np.where(np.abs(dz) > 1e-12, dz, 1.0)
    t = (z - o[..., 2]) / dz_safe
    p = o + t[..., None] * d
    ok = (np.abs(dz) > 1e-12) & (t > T_MIN) & (p[..., 0] ** 2 + p[..., 1] ** 2 <= radius * radius)
    t = np.where(ok, t, np.inf)
    n = np.zeros(t.shape + (3,))
    n[..., 2] = facing
    return t, n


_Z = np.array([0.0, 0.0, 1.0])
_X = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class Cylinder:
    """Solid cylinder about the local z axis from ``z0`` to ``z1`` (m), with flat end caps."""

    radius: float
    z0: float
    z1: float

    def intersect(self, o: np.ndarray, d: np.ndarray) -> Hit:
        t, n = _tube_hit(o, d, self.radius, self.z0, self.z1)
        side = Hit(t, n, np.broadcast_to(_Z, n.shape))
        for z, facing in ((self.z0, -1.0), (self.z1, 1.0)):
            tc, nc = _disk_hit(o, d, z, self.radius, facing)
            side = Hit.closest(side, Hit(tc, nc, np.broadcast_to(_X, nc.shape)))
        return side


@dataclass(frozen=True)
class Capsule:
    """Cylinder about local z from ``z0`` to ``z1`` (m) with hemispherical ends."""

    radius: float
    z0: float
    z1: float

    def intersect(self, o: np.ndarray, d: np.ndarray) -> Hit:
        t, n = _tube_hit(o, d, self.radius, self.z0, self.z1)
        best = Hit(t, n, np.broadcast_to(_Z, n.shape))
        for z in (self.z0, self.z1):
            ts, ns = _sphere_hit(o, d, np.array([0.0, 0.0, z]), self.radius)
            best = Hit.closest(best, Hit(ts, ns, np.broadcast_to(_Z, ns.shape)))
        return best


@dataclass(frozen=True)
class Disk:
    """Flat disk of ``radius`` m in the local z = 0 plane, visible from both sides."""

    radius: float

    def intersect(self, o: np.ndarray, d: np.ndarray) -> Hit:
        t, n = _disk_hit(o, d, 0.0, self.radius, 1.0)
        # Normal faces the incoming ray.
        n = np.where((d[..., 2] > 0)[..., None], -n, n)
        return Hit(t, n, np.broadcast_to(_X, n.shape))


@dataclass(frozen=True)
class Box:
    """Axis-aligned box in the local frame, centred at the origin, full sizes ``size`` (m)."""

    size: tuple[float, float, float]

    def intersect(self, o: np.ndarray, d: np.ndarray) -> Hit:
        half = np.asarray(self.size, dtype=float) / 2
        o, d = np.broadcast_arrays(o, d)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (-half - o) * inv
            t2 = (half - o) * inv
        # Rays parallel to a slab: inside → (-inf, inf), outside → empty.
        parallel = d == 0
        inside = np.abs(o) <= half
        t1 = np.where(parallel, np.where(inside, -np.inf, np.inf), t1)
        t2 = np.where(parallel, np.where(inside, np.inf, -np.inf), t2)
        tmin = np.minimum(t1, t2)
        tmax = np.maximum(t1, t2)
        t_enter = tmin.max(axis=-1)
        t_exit = tmax.min(axis=-1)
        axis = tmin.argmax(axis=-1)
        ok = (t_enter <= t_exit) & (t_enter > T_MIN)
        t = np.where(ok, t_enter, np.inf)
        n = np.zeros(o.shape)
        sign = -np.sign(np.take_along_axis(d, axis[..., None], axis=-1))[..., 0]
        np.put_along_axis(n, axis[..., None], sign[..., None], axis=-1)
        tangent = np.roll(np.abs(n), 1, axis=-1)
        return Hit(t, n, tangent)


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangle mesh, ``triangles`` (T, 3, 3) vertices in m in the local frame (Möller–Trumbore)."""

    triangles: np.ndarray

    def intersect(self, o: np.ndarray, d: np.ndarray) -> Hit:
        tri = np.asarray(self.triangles, dtype=float)
        v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        o, d = np.broadcast_arrays(o, d)
        shape = o.shape[:-1]
        o2, d2 = o.reshape(-1, 1, 3), d.reshape(-1, 1, 3)
        p = np.cross(d2, e2)
        det = np.sum(e1 * p, axis=-1)
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o2 - v0
        u = np.sum(s * p, axis=-1) * inv
        qv = np.cross(s, e1)
        v = np.sum(d2 * qv, axis=-1) * inv
        t = np.sum(e2 * qv, axis=-1) * inv
        ok &= (u >= 0) & (v >= 0) & (u + v <= 1) & (t > T_MIN)
        t = np.where(ok, t, np.inf)
        k = np.argmin(t, axis=1)
        t_best = t[np.arange(len(t)), k]
        n = np.cross(e1, e2)
        n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
        n_hit = n[k]
        facing = np.sum(n_hit * d.reshape(-1, 3), axis=-1) > 0
        n_hit = np.where(facing[:, None], -n_hit, n_hit)
        return Hit(t_best.reshape(shape), n_hit.reshape(shape + (3,)), _any_perpendicular(n_hit).reshape(shape + (3,)))

    @staticmethod
    def from_stl(path) -> "Mesh":
        """Read a binary STL file (vertices taken as metres)."""
        data = open(path, "rb").read()
        count = int(np.frombuffer(data[80:84], "<u4")[0])
        rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
        if len(data) < 84 + rec.itemsize * count:
            raise ValueError(f"{path}: truncated or ASCII STL ({len(data)} bytes for {count} triangles)")
        tris = np.frombuffer(data[84:84 + rec.itemsize * count], dtype=rec)["v"].astype(float)
        return Mesh(tris)
