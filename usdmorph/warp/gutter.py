"""The gutter beyond the seam-aware ring: every texel no triangle covers takes the value of
the nearest texel that has one (a two-pass exact nearest search, then a gather).
"""

from __future__ import annotations

import numba
import numpy as np

from ..channels import TRANSPARENT, has_alpha

_COLUMN_BLOCK = 16  # columns per parallel task in the column pass (row-contiguous reads)


@numba.njit(cache=True, nogil=True, parallel=True)
def _nearest_known(known):
    """(h, w, 2) int32 offsets (dy, dx) from every texel to a nearest known texel: the exact
    Euclidean feature transform of Felzenszwalb and Huttenlocher (2012), separable, so both
    passes run in parallel: the nearest known row in every column, then per row the lower
    envelope of the parabolas (x - u)² + dy(u)². Ties go to the lower row, then the lower
    column, whatever the thread count. Needs at least one known texel."""
    h, w = known.shape
    near_row = np.empty((h, w), np.int32)  # nearest known row in the column, -1 if none
    blocks = (w + _COLUMN_BLOCK - 1) // _COLUMN_BLOCK
    for blk in numba.prange(blocks):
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
    for y in numba.prange(h):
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


@numba.njit(cache=True, nogil=True, parallel=True)
def _dilate(img, off):
    h, w, ch = img.shape
    for y in numba.prange(h):
        for x in range(w):
            dy = off[y, x, 0]
            dx = off[y, x, 1]
            if dy != 0 or dx != 0:
                for c in range(ch):
                    img[y, x, c] = img[y + dy, x + dx, c]


def dilate_gutter(img: np.ndarray, known: np.ndarray) -> None:
    """Fill every texel of ``img`` (h, w, ch) where ``known`` is False, in place, with the colour
    of a nearest known texel: each island's colours run out to halfway to the next island, so
    MIP levels averaging an island's border see that island, not its neighbours."""
    _dilate(img, _nearest_known(np.ascontiguousarray(known)))


def unpremultiply(pixels: np.ndarray, layout: str) -> np.ndarray:
    """(h, w, c) premultiplied -> straight, alpha clamped to [0, 1] (sharp filters overshoot).
    Fully transparent texels have no colour of their own: they take the straight colour of the
    nearest texel that has some alpha, so a renderer's own filtering at a cut-out's edge does
    not pull in black."""
    if not has_alpha(layout):
        return pixels
    alpha = np.clip(pixels[..., -1:], 0.0, 1.0)
    seen = alpha[..., 0] > TRANSPARENT
    colour = np.where(seen[..., None], pixels[..., :-1] / np.maximum(alpha, TRANSPARENT), 0.0).astype(np.float32)
    if seen.any() and not seen.all():
        dilate_gutter(colour, seen)
    return np.ascontiguousarray(np.concatenate([colour, alpha], axis=2), dtype=np.float32)
