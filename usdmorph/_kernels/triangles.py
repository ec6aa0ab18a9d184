"""Per-triangle figures of (t, 3, 2) float64 triangles, and welding a per-corner UV map
(``usdmorph/triangles.py`` is their face; the same bits as its numpy expressions, tested)."""

from __future__ import annotations

import numpy as np

from ._jit import kernel


@kernel
def signed_areas(t):
    """(t,) signed areas, positive for counter-clockwise corners."""
    out = np.empty(t.shape[0])
    for i in range(t.shape[0]):
        a0, a1 = t[i, 1, 0] - t[i, 0, 0], t[i, 1, 1] - t[i, 0, 1]
        b0, b1 = t[i, 2, 0] - t[i, 0, 0], t[i, 2, 1] - t[i, 0, 1]
        out[i] = 0.5 * (a0 * b1 - a1 * b0)
    return out


@kernel
def degenerate(t, k_area, k_noise):
    """(t,) bool: twice the area at most ``k_area`` times the longest edge squared plus
    ``k_noise`` times the longest edge."""
    out = np.empty(t.shape[0], dtype=np.bool_)
    for i in range(t.shape[0]):
        a0, a1 = t[i, 1, 0] - t[i, 0, 0], t[i, 1, 1] - t[i, 0, 1]
        b0, b1 = t[i, 2, 0] - t[i, 0, 0], t[i, 2, 1] - t[i, 0, 1]
        c0, c1 = b0 - a0, b1 - a1
        longest2 = max(max(a0 * a0 + a1 * a1, b0 * b0 + b1 * b1), c0 * c0 + c1 * c1)
        out[i] = abs(a0 * b1 - a1 * b0) <= k_area * longest2 + k_noise * np.sqrt(longest2)
    return out


@kernel
def weld(points, st):
    """(values (k, 2), corner_index (n,)): corners (their mesh point ``points`` (n,) int64 >= 0,
    their ``st`` (n, 2)) counted into their points in file order, each point's few corners
    sorted by (s, t) (stable), equal neighbours merged into one value; linear time."""
    n = len(points)
    start = np.zeros(points.max() + 2, dtype=np.int64)
    for i in range(n):
        start[points[i] + 1] += 1
    for p in range(1, len(start)):
        start[p] += start[p - 1]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[points[i]]] = i
        fill[points[i]] += 1
    for p in range(len(start) - 1):
        for j in range(start[p] + 1, start[p + 1]):
            c = order[j]
            k = j - 1
            while k >= start[p] and (st[order[k], 0] > st[c, 0] or (st[order[k], 0] == st[c, 0] and st[order[k], 1] > st[c, 1])):
                order[k + 1] = order[k]
                k -= 1
            order[k + 1] = c
    corner_index = np.empty(n, dtype=np.int64)
    values = np.empty((n, 2))
    group = -1
    for j in range(n):
        c = order[j]
        if j == 0 or points[c] != points[order[j - 1]] or st[c, 0] != st[order[j - 1], 0] or st[c, 1] != st[order[j - 1], 1]:
            group += 1
            values[group, 0], values[group, 1] = st[c, 0], st[c, 1]
        corner_index[c] = group
    return values[: group + 1].copy(), corner_index
