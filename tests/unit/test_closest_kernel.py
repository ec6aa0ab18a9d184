"""The closest-point kernel (``_kernels/src/closest.cpp`` through ``correspond/surface.py``)
against an independent brute force: every triangle tried, the point found by projecting onto
the plane when it falls inside, else the nearest of the three edges' closest points."""

from __future__ import annotations

import numpy as np

from usdmorph import _kernels
from usdmorph.correspond.surface import Surface


def _brute(points: np.ndarray, tris: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """(q,) the distance from each query to the nearest triangle, every triangle tried."""
    a, b, c = (points[tris[:, k]] for k in range(3))
    best = np.full(len(queries), np.inf)
    for i, p in enumerate(queries):
        n = np.cross(b - a, c - a)
        nn = np.maximum((n * n).sum(axis=1), 1e-300)
        foot = p - ((p - a) * n).sum(axis=1, keepdims=True) / nn[:, None] * n
        inside = nn > 1e-200  # a degenerate triangle has no plane: its edges only
        for u, v in ((a, b), (b, c), (c, a)):  # the foot on the inner side of every edge
            inside &= (np.cross(v - u, foot - u) * n).sum(axis=1) >= 0
        d = np.where(inside, np.linalg.norm(p - foot, axis=1), np.inf)
        for u, v in ((a, b), (b, c), (c, a)):
            e = v - u
            t = np.clip(((p - u) * e).sum(axis=1) / np.maximum((e * e).sum(axis=1), 1e-300), 0.0, 1.0)
            d = np.minimum(d, np.linalg.norm(p - (u + t[:, None] * e), axis=1))
        best[i] = d.min()
    return best


def test_closest_points_match_a_brute_force_on_scattered_triangles():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(600, 3))
    tris = rng.integers(0, len(points), size=(400, 3))
    tris = tris[(tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])]
    tris = np.vstack([tris, [[0, 1, 1]]])  # and a degenerate one (an edge)
    queries = rng.normal(size=(300, 3)) * 1.5
    surface = Surface(points, tris)
    for threads in (1, 2):
        with _kernels.threads(threads):
            hit = surface.closest(queries)
        want = _brute(points, tris, queries)
        assert np.allclose(hit.distance, want, rtol=0, atol=1e-12)
        # the point is on the triangle it names, at the distance it gives
        on = np.einsum("qk,qkd->qd", hit.bary, points[tris[hit.tri]])
        assert np.allclose(on, hit.point) and np.allclose(np.linalg.norm(on - queries, axis=1), hit.distance)
        assert (hit.bary >= 0).all() and np.allclose(hit.bary.sum(axis=1), 1.0)


def test_closest_points_of_points_on_the_surface_are_themselves():
    rng = np.random.default_rng(1)
    points = rng.random((50, 3))
    tris = np.array([[i, i + 1, i + 2] for i in range(0, 48, 3)])
    surface = Surface(points, tris)
    t = rng.integers(0, len(tris), 200)
    w = rng.dirichlet((1, 1, 1), 200)
    on = np.einsum("qk,qkd->qd", w, points[tris[t]])
    hit = surface.closest(on)
    assert hit.distance.max() < 1e-12
    empty = Surface(points, np.zeros((0, 3), np.int64)).closest(on[:3])
    assert np.isinf(empty.distance).all()
