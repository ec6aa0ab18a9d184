"""The gutter's nearest-known-texel search and the gather that fills it (``warp/gutter.py`` is
their face)."""

from __future__ import annotations

import numpy as np

from ._jit import parallel, prange

_COLUMN_BLOCK = 16  # columns per parallel task in the column pass (row-contiguous reads)


@parallel
def nearest_known(known):
    """(h, w, 2) int32 offsets (dy, dx) from every texel to a nearest known texel: the exact
    Euclidean feature transform of Felzenszwalb and Huttenlocher (2012), separable, so both
    passes run in parallel: the nearest known row in every column, then per row the lower
    envelope of the parabolas (x - u)² + dy(u)². Ties go to the lower row, then the lower
    column, whatever the thread count. Needs at least one known texel."""
    h, w = known.shape
    near_row = np.empty((h, w), np.int32)  # nearest known row in the column, -1 if none
    blocks = (w + _COLUMN_BLOCK - 1) // _COLUMN_BLOCK
    for blk in prange(blocks):
        x0 = blk * _COLUMN_BLOCK
        x1 = min(x0 + _COLUMN_BLOCK, w)
        last = np.full(x1 - x0, -1, np.int64)
        for y in range(h):  # downwards: the nearest known row above
            for x in range(x0, x1):
                if known[y, x]:
                    last[x - x0] = y
                near_row[y, x] = last[x - x0]
        nxt = np.full(x1 - x0, -1, np.int64)
        for y in range(h - 1, -1, -1):  # upwards: keep the row below where it is strictly nearer
            for x in range(x0, x1):
                if known[y, x]:
                    nxt[x - x0] = y
                below = nxt[x - x0]
                above = near_row[y, x]
                if below >= 0 and (above < 0 or below - y < y - above):
                    near_row[y, x] = below
    off = np.empty((h, w, 2), np.int32)
    for y in prange(h):
        f = np.empty(w)
        v = np.empty(w, np.int64)
        z = np.empty(w + 1)
        for u in range(w):
            r = near_row[y, u]
            f[u] = np.inf if r < 0 else float((r - y) * (r - y))
        k = -1
        for q in range(w):
            if f[q] == np.inf:
                continue
            if k < 0:
                k = 0
                v[0] = q
                z[0] = -np.inf
                z[1] = np.inf
                continue
            sq = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
            while sq <= z[k]:
                k -= 1
                sq = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
            k += 1
            v[k] = q
            z[k] = sq
            z[k + 1] = np.inf
        j = 0
        for x in range(w):
            while z[j + 1] < x:
                j += 1
            u = v[j]
            off[y, x, 0] = near_row[y, u] - y
            off[y, x, 1] = u - x
    return off


@parallel
def dilate(img, off):
    """Each texel whose offset (dy, dx) in ``off`` is not (0, 0) takes the value of the texel there."""
    h, w, ch = img.shape
    for y in prange(h):
        for x in range(w):
            dy = off[y, x, 0]
            dx = off[y, x, 1]
            if dy != 0 or dx != 0:
                for c in range(ch):
                    img[y, x, c] = img[y + dy, x + dx, c]
