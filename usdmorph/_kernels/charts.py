"""Charts and the triangle graph: boundary edges that cross within a chart, the breadth-first
walk over neighbouring triangles, and the angle unwrapping along it (``uv/injectivity.py``,
``uv/arap.py`` and ``shape/path.py`` are their faces)."""

from __future__ import annotations

import numpy as np

from ._jit import inline, kernel


@inline
def _orient(ax, ay, bx, by, cx, cy):
    """Twice the signed area of (a, b, c)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@kernel
def crossings(values, edges, chart, order, count, crossed):
    """Per chart, the number of pairs of its boundary edges that properly cross (edges
    sorted by chart then by smallest x in ``order``; a sweep in x within each chart);
    ``crossed`` (m,) is set for every edge of such a pair."""
    out = np.zeros(count, dtype=np.int64)
    m = len(order)
    for oi in range(m):
        i = order[oi]
        a0, a1 = edges[i, 0], edges[i, 1]
        ax, ay, bx, by = values[a0, 0], values[a0, 1], values[a1, 0], values[a1, 1]
        xmax = max(ax, bx)
        ymin, ymax = min(ay, by), max(ay, by)
        for oj in range(oi + 1, m):
            j = order[oj]
            if chart[j] != chart[i]:
                break
            b0, b1 = edges[j, 0], edges[j, 1]
            cx, cy, dx, dy = values[b0, 0], values[b0, 1], values[b1, 0], values[b1, 1]
            if min(cx, dx) > xmax:
                break
            if max(cy, dy) < ymin or min(cy, dy) > ymax:
                continue
            if b0 == a0 or b0 == a1 or b1 == a0 or b1 == a1:
                continue
            d1 = _orient(ax, ay, bx, by, cx, cy)
            d2 = _orient(ax, ay, bx, by, dx, dy)
            d3 = _orient(cx, cy, dx, dy, ax, ay)
            d4 = _orient(cx, cy, dx, dy, bx, by)
            if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
                out[chart[i]] += 1
                crossed[i] = True
                crossed[j] = True
    return out


@kernel
def breadth_first(indptr, indices, seeds, use):
    """(order, parent): the ``use`` triangles in breadth-first order over the CSR graph
    (``mesh.triangle_adjacency``), a new tree from each of ``seeds`` not reached yet, in their
    order; ``parent`` (t,) the triangle each was reached from, -1 for a tree's root and for
    triangles not reached. Neighbours are visited in CSR order."""
    t = len(use)
    seen = np.zeros(t, dtype=np.bool_)
    order = np.empty(t, dtype=np.int64)
    parent = np.full(t, -1, dtype=np.int64)
    tail = 0
    for s in seeds:
        if seen[s] or not use[s]:
            continue
        seen[s] = True
        head = tail
        order[tail] = s
        tail += 1
        while head < tail:
            i = order[head]
            head += 1
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                if seen[j] or not use[j]:
                    continue
                seen[j] = True
                parent[j] = i
                order[tail] = j
                tail += 1
    return order[:tail].copy(), parent


@kernel
def unwrap_along(gamma, order, parent):
    """Angles ``gamma`` (t,) with whole turns added so that each differs from its parent's (in
    ``breadth_first``'s order) by less than half a turn."""
    out = gamma.copy()
    for n in range(len(order)):
        j = order[n]
        i = parent[j]
        if i < 0:
            continue
        d = out[j] - out[i]
        d -= 2.0 * np.pi * np.floor((d + np.pi) / (2.0 * np.pi))
        out[j] = out[i] + d
    return out
