"""Charts and the triangle graph: boundary edges that cross within a chart, the breadth-first
walk over neighbouring triangles, and the angle unwrapping along it (``src/charts.cpp``;
``uv/injectivity.py``, ``uv/arap.py`` and ``shape/path.py`` are the faces)."""

from __future__ import annotations

import numpy as np

from . import _c, _native


def crossings(values, edges, chart, order, count, crossed):
    """(count,) int64: per chart, the pairs of its boundary edges (``edges`` (m, 2) int64 into
    ``values`` (k, 2) float64, their ``chart`` (m,) int64, sorted by chart then smallest x in
    ``order``) that properly cross; ``crossed`` (m,) bool is set for every edge of such a pair."""
    out = np.zeros(count, dtype=np.int64)
    _native.crossings(_c(values), _c(edges), _c(chart), _c(order), out, crossed)
    return out


def breadth_first(indptr, indices, seeds, use):
    """(order, parent): the ``use`` triangles in breadth-first order over the CSR graph
    (``mesh.triangle_adjacency``, int64), a new tree from each of ``seeds`` not reached yet, in
    their order; ``parent`` (t,) the triangle each was reached from, -1 for a root and for
    triangles not reached. Neighbours are visited in CSR order."""
    t = len(use)
    order = np.empty(t, dtype=np.int64)
    parent = np.empty(t, dtype=np.int64)
    reached = _native.breadth_first(_c(indptr), _c(indices), _c(seeds), _c(use), order, parent)
    return order[:reached].copy(), parent


def unwrap_along(gamma, order, parent):
    """Angles ``gamma`` (t,) float64 with whole turns added so that each differs from its
    parent's (in ``breadth_first``'s order) by less than half a turn."""
    gamma = _c(gamma)
    out = np.empty_like(gamma)
    _native.unwrap_along(gamma, _c(order), _c(parent), out)
    return out
