"""Closest points on a triangle mesh (``src/closest.cpp``; ``correspond/surface.py`` is the
face): a bounding-volume hierarchy built once per surface, and queries that walk it."""

from __future__ import annotations

import numpy as np

from . import _c, _native, thread_count

#: triangles per leaf of the tree
LEAF = 4


def build(tri):
    """The tree over ``tri`` (t, 3, 3) float64 triangles: (lo (N, 3), hi (N, 3), child (N, 2),
    order (t,)), a leaf's child row being (-1 - first, last) of its run of ``order``."""
    tri = _c(tri, dtype=np.float64)
    t = len(tri)
    cap = max(1, 2 * ((t + LEAF - 1) // LEAF) + 1) if t else 0
    cap = max(cap, 2 * t + 1) if t else 0  # a median split may leave leaves of one triangle
    lo, hi = np.empty((cap, 3)), np.empty((cap, 3))
    child, order = np.empty((cap, 2), dtype=np.int64), np.empty(t, dtype=np.int64)
    used = _native.build_tree(tri, LEAF, lo, hi, child, order)
    return lo[:used].copy(), hi[:used].copy(), child[:used].copy(), order


def query(tri, tree, queries):
    """(squared distances (q,), triangles (q,), barycentrics (q, 3)) of the closest point on
    ``tri`` (the triangles ``tree`` was built over) to each query."""
    lo, hi, child, order = tree
    q = _c(queries, dtype=np.float64).reshape(-1, 3)
    dist2, tris, bary = np.empty(len(q)), np.empty(len(q), dtype=np.int64), np.empty((len(q), 3))
    _native.closest_points(thread_count(), _c(tri, dtype=np.float64), lo, hi, child, order, q, dist2, tris, bary)
    return dist2, tris, bary
