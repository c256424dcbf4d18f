# SPDX-License-Identifier: MIT
"""Kuhn, Delaunay and nearest interpolation over joint space."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

from tofprox.method import DelaunayInterpolator, GridSpec, KuhnInterpolator, NearestInterpolator
from tofprox.method._interpolate import blend


@pytest.fixture
def grid():
    return GridSpec((3, 4, 5), (-np.pi, -5 * np.pi / 6, -np.pi / 2), (np.pi / 12,) * 3, (5, 6, 4))


def _inside_queries(grid, n, rng):
    lo, hi = np.array(grid.start), np.array(grid.stop)
    return lo + (hi - lo) * rng.random((n, 3))


def test_kuhn_is_exact_on_affine_fields(grid):
    rng = np.random.default_rng(0)
    nodes = grid.nodes()
    A = rng.normal(size=(3, 7))
    values = nodes @ A + rng.normal(size=7)
    q = _inside_queries(grid, 2000, rng)
    q = np.concatenate([q, np.array([grid.start, grid.stop])])    # both corners, incl. upper edge
    v, w, inside = KuhnInterpolator(grid).locate(q)
    assert inside.all()
    np.testing.assert_allclose(blend(values, v, w), q @ A + (values - nodes @ A)[0], atol=1e-11)
    assert (w >= -1e-15).all() and np.allclose(w.sum(axis=1), 1.0)


def test_kuhn_reproduces_grid_nodes(grid):
    rng = np.random.default_rng(1)
    nodes = grid.nodes()
    values = rng.normal(size=(len(nodes), 5))
    v, w, inside = KuhnInterpolator(grid).locate(nodes)
    assert inside.all()
    np.testing.assert_allclose(blend(values, v, w), values, atol=1e-12)


def test_kuhn_agrees_with_delaunay_on_the_same_triangulation(grid):
    """Pin the triangulation: hand scipy the Kuhn simplices and compare barycentric results."""
    rng = np.random.default_rng(2)
    nodes = grid.nodes()
    values = rng.normal(size=(len(nodes), 4))   # not affine: only the same simplices agree
    kuhn = KuhnInterpolator(grid)
    simplices = kuhn.simplices()
    assert len(simplices) == 6 * np.prod(np.array(grid.count) - 1)
    q = _inside_queries(grid, 500, rng)
    v, w, _ = kuhn.locate(q)
    # For every query, compute barycentric coordinates in each Kuhn simplex with scipy's machinery
    # (a Delaunay object of that simplex's 4 points), pick the one containing q.
    ref = np.empty((len(q), 4))
    for i, qi in enumerate(q):
        cell = v[i, 0]
        cands = simplices[simplices[:, 0] == cell]
        for s in cands:
            tri = Delaunay(nodes[s])
            if tri.find_simplex(qi, tol=1e-12) >= 0:
                T = tri.transform[0]
                b = T[:3] @ (qi - T[3])
                bary = np.append(b, 1 - b.sum())
                ref[i] = bary @ values[s[tri.simplices[0]]]
                break
        else:
            pytest.fail(f"query {qi} in no Kuhn simplex of its cell")
    np.testing.assert_allclose(blend(values, v, w), ref, atol=1e-10)


def test_delaunay_path_exact_on_affine_fields(grid):
    rng = np.random.default_rng(3)
    nodes = grid.nodes()
    A = rng.normal(size=(3, 2))
    interp = DelaunayInterpolator(nodes)
    q = _inside_queries(grid, 300, rng) * 0.999 + 0.001 * np.array(grid.start)
    v, w, inside = interp.locate(q)
    assert inside.all()
    np.testing.assert_allclose(blend(nodes @ A, v, w), q @ A, atol=1e-6)   # QJ joggles ~1e-11 rad


@pytest.mark.parametrize("make", [lambda g: KuhnInterpolator(g),
                                  lambda g: DelaunayInterpolator(g.nodes()),
                                  lambda g: NearestInterpolator(g.nodes(), g)])
def test_out_of_range_is_flagged(grid, make):
    interp = make(grid)
    inside_q = np.array(grid.start) + 0.5 * np.array(grid.step)
    outside = np.array([
        np.array(grid.start) - [0.01, 0, 0],
        np.array(grid.stop) + [0, 0, 0.01],
        inside_q + [0, 10.0, 0],
    ])
    _, _, flags = interp.locate(np.vstack([inside_q, outside]))
    assert flags.tolist() == [True, False, False, False]


def test_nearest_returns_the_nearest_node(grid):
    nodes = grid.nodes()
    q = nodes[17] + 0.2 * np.array(grid.step)
    v, w, inside = NearestInterpolator(nodes, grid).locate(q[None])
    assert v[0, 0] == 17 and w[0, 0] == 1.0 and inside[0]


def test_grid_subsample_and_inference(grid):
    coarse, flat = grid.subsample(2)
    assert coarse.count == (3, 3, 2)
    np.testing.assert_allclose(grid.nodes()[flat], coarse.nodes())
    shuffled = grid.nodes()[np.random.default_rng(4).permutation(grid.n_poses)]
    inferred = GridSpec.infer(shuffled, grid.joints)
    assert inferred.count == grid.count
    np.testing.assert_allclose(inferred.step, grid.step)
    assert GridSpec.infer(shuffled[1:], grid.joints) is None


def test_kuhn_single_query_path_matches_batch(grid):
    rng = np.random.default_rng(7)
    kuhn = KuhnInterpolator(grid)
    q = np.concatenate([_inside_queries(grid, 200, rng), grid.nodes()[:20], [grid.stop, grid.start]])
    v, w, _ = kuhn.locate(q)
    for i, qi in enumerate(q):
        verts, weights = kuhn.locate_one(qi)
        values = np.random.default_rng(i).normal(size=(grid.n_poses, 2))
        np.testing.assert_allclose(weights @ values[verts], blend(values, v[i:i + 1], w[i:i + 1])[0],
                                   atol=1e-12)
    assert kuhn.locate_one(np.array(grid.stop) + [0, 0.01, 0]) is None


def test_kuhn_single_query_gives_the_same_numbers_as_the_batch(grid):
    """Bit for bit, including ties between fractions (nodes, cell faces, equal offsets)."""
    rng = np.random.default_rng(8)
    kuhn = KuhnInterpolator(grid)
    step = np.array(grid.step)
    ties = np.array(grid.start) + step * (np.array([1, 2, 1]) + 0.25)          # all fractions equal
    faces = np.array(grid.start) + step * np.array([1.5, 2.0, 0.75])           # one fraction zero
    q = np.concatenate([_inside_queries(grid, 300, rng), grid.nodes(), [ties, faces, grid.stop]])
    v, w, inside = kuhn.locate(q)
    assert inside.all()
    for i, qi in enumerate(q):
        for query in (qi, qi.tolist()):                      # an array or a list of floats
            verts, weights = kuhn.locate_one(query)
            assert verts == v[i].tolist()
            np.testing.assert_array_equal(weights, w[i])
    for outside in (np.array(grid.start) - [1e-6, 0, 0], np.array(grid.stop) + [0, 0, 1e-6]):
        assert kuhn.locate_one(outside) is None and not kuhn.locate(outside[None])[2][0]
    with pytest.raises(ValueError, match="3 joint angles"):
        kuhn.locate_one([0.0, 0.0])


@pytest.mark.parametrize("n, k, width", [(1, 4, 7), (3000, 4, 132), (500, 1, 5), (700, 3, 0)])
def test_blend_equals_the_gather_einsum(n, k, width):
    """Blocked take + multiply-add gives exactly the einsum over the (N, k, b) gather."""
    rng = np.random.default_rng(n + k)
    shape = (40, width) if width else (40,)
    values = rng.normal(size=shape)
    vertices = rng.integers(0, 40, (n, k))
    weights = rng.dirichlet(np.ones(k), n)
    expected = np.einsum("nk,nk...->n...", weights, values[vertices])
    # (einsum reduces a 1-D gather in another order, so per-pose scalars agree to rounding only)
    def same(a, b):
        if width:
            np.testing.assert_array_equal(a, b)
        else:
            np.testing.assert_allclose(a, b, rtol=1e-13)
    same(blend(values, vertices, weights), expected)
    out = np.full((n,) + shape[1:], np.nan)
    assert blend(values, vertices, weights, out=out) is out
    same(out, expected)


def test_blend_refuses_vertices_outside_the_values():
    values = np.zeros((5, 3))
    with pytest.raises(IndexError, match="5 poses"):
        blend(values, np.array([[0, 5]]), np.array([[0.5, 0.5]]))
    with pytest.raises(IndexError):
        blend(values, np.array([[-1, 0]]), np.array([[0.5, 0.5]]))
    assert blend(values, np.zeros((0, 2), dtype=np.intp), np.zeros((0, 2))).shape == (0, 3)


@pytest.mark.parametrize("spec", [
    GridSpec((4,), (0.1,), (0.3,), (5,)),
    GridSpec((3, 5), (-1.0, 0.5), (0.2, 0.25), (4, 3)),
    GridSpec((3, 4, 5), (-np.pi, -5 * np.pi / 6, -np.pi / 2), (np.pi / 12,) * 3, (5, 6, 4)),
    GridSpec((2, 3, 4, 5), (0.0, 0.1, 0.2, 0.3), (0.5, 0.4, 0.3, 0.2), (3, 2, 4, 3)),
])
def test_kuhn_single_query_matches_batch_in_every_dimension_and_at_the_edges(spec):
    """locate_one (the written-out 3-joint case and the general loop) = locate, bit for bit:
    every order of fractions with ties, cell faces and the range edges (within tolerance)."""
    kuhn = KuhnInterpolator(spec)
    d = len(spec.count)
    rng = np.random.default_rng(12 + d)
    lo, hi, step = np.array(spec.start), np.array(spec.stop), np.array(spec.step)
    cell = rng.integers(0, np.array(spec.count) - 1, (600, d))
    frac = rng.choice([0.0, 0.25, 0.5, 0.75, 1.0, 0.3], (600, d))     # many ties and faces
    q = np.concatenate([lo + step * (cell + frac), lo + (hi - lo) * rng.random((200, d)),
                        [lo - 0.5e-9 * step, hi + 0.5e-9 * step]])       # just outside, within tol
    v, w, inside = kuhn.locate(q)
    assert inside.all()
    for i, qi in enumerate(q):
        verts, weights = kuhn.locate_one(qi.tolist())
        assert verts == v[i].tolist()
        np.testing.assert_array_equal(weights, w[i])
        assert weights.dtype == np.float64 and all(type(k) is int for k in verts)
    for a in range(d):
        for edge, sign in ((lo, -1.0), (hi, 1.0)):
            outside = edge.copy()
            outside[a] += sign * 1e-6
            assert kuhn.locate_one(outside) is None and not kuhn.locate(outside[None])[2][0]
            nan = edge.copy()
            nan[a] = np.nan
            assert kuhn.locate_one(nan) is None
