# SPDX-License-Identifier: MIT
"""Ray–primitive intersections: hits lie on the surface, the ray is outside just before it."""

import numpy as np
import pytest

from tofprox.sim.geometry import Box, Capsule, Cylinder, Disk, Sphere
from tofprox.sim.parts import _shape_distance

SHAPES = [Sphere(0.05), Cylinder(0.04, -0.1, 0.05), Capsule(0.03, -0.05, 0.08), Box((0.1, 0.06, 0.2)),
          Disk(0.05)]


def random_rays(rng, n):
    # Origins on a 0.5 m sphere, aimed near the origin.
    o = rng.normal(size=(n, 3))
    o = 0.5 * o / np.linalg.norm(o, axis=1, keepdims=True)
    target = rng.uniform(-0.08, 0.08, (n, 3))
    d = target - o
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: type(s).__name__)
def test_hits_are_on_the_surface_and_first(shape):
    rng = np.random.default_rng(1)
    o, d = random_rays(rng, 4000)
    hit = shape.intersect(o, d)
    ok = np.isfinite(hit.t)
    assert 0.1 < ok.mean() < 1.0
    p = o[ok] + hit.t[ok, None] * d[ok]
    assert np.abs(_shape_distance(shape, p)).max() < 1e-9
    before = o[ok] + (hit.t[ok, None] - 1e-4) * d[ok]
    if not isinstance(shape, Disk):
        assert _shape_distance(shape, before).min() > 0
    # Normals are unit vectors facing the incoming ray.
    n = hit.normal[ok]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-9)
    assert np.all(np.sum(n * d[ok], axis=1) <= 1e-12)


@pytest.mark.parametrize("shape", SHAPES[:4], ids=lambda s: type(s).__name__)
def test_misses_never_pass_through_the_solid(shape):
    rng = np.random.default_rng(2)
    o, d = random_rays(rng, 2000)
    hit = shape.intersect(o, d)
    miss = ~np.isfinite(hit.t)
    ts = np.linspace(0, 1.0, 2001)
    pts = o[miss, None, :] + ts[None, :, None] * d[miss, None, :]
    assert _shape_distance(shape, pts).min() > 0


def test_known_answers():
    o = np.array([0.0, 0.0, -1.0])
    d = np.array([0.0, 0.0, 1.0])
    assert Sphere(0.5).intersect(o, d).t == pytest.approx(0.5)
    assert Box((1, 1, 1)).intersect(o, d).t == pytest.approx(0.5)
    assert Cylinder(0.5, -0.2, 0.2).intersect(o, d).t == pytest.approx(0.8)
    assert Capsule(0.3, -0.2, 0.2).intersect(o, d).t == pytest.approx(0.5)
    side = Cylinder(0.5, -0.2, 0.2).intersect(np.array([-1.0, 0, 0]), np.array([1.0, 0, 0]))
    assert side.t == pytest.approx(0.5)
    np.testing.assert_allclose(side.tangent, [0, 0, 1])


def test_binary_stl_is_read_and_a_truncated_one_is_refused(tmp_path):
    from tofprox.sim.geometry import Mesh

    tri = np.array([[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.2, 0.3]]], dtype="<f4")
    rec = np.zeros(1, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["v"] = tri
    good = tmp_path / "one.stl"
    good.write_bytes(b"\0" * 80 + np.uint32(1).tobytes() + rec.tobytes())
    np.testing.assert_allclose(Mesh.from_stl(good).triangles, tri, rtol=1e-6)
    bad = tmp_path / "cut.stl"
    bad.write_bytes(good.read_bytes()[:-10])
    with pytest.raises(ValueError, match="cut.stl: truncated"):
        Mesh.from_stl(bad)
