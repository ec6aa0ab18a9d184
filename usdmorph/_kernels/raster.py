"""Triangles into a texel grid: exact coverage, the gutter ring, the overlap count.

The three share one band sweep (``_sweep``): rows are split into bands of ``BAND`` rows run in
parallel; each band visits the triangles that reach it in index order (``_bin_bands``), so the
result is the same as one sequential pass, whatever the thread count. Triangles are (t, 3, 2)
float64 in continuous pixel coordinates (``raster.uv_to_pixel``).
"""

from __future__ import annotations

import numpy as np

from ..tolerances import EDGE_SLACK, PIXEL_AREA, STRICTLY_INSIDE
from ._jit import inline, kernel, parallel, prange
from .geometry import barycentric, closest_on_segment

BAND = 32  # rows per parallel band

COVER, RING, COUNT = 0, 1, 2  # what ``_sweep`` does to each texel near a triangle


@kernel
def _bin_bands(tri_px, height, pad):
    """Triangles per band of rows, each band's list in increasing triangle index (CSR: band b's
    triangles are ``order[start[b]:start[b + 1]]``), so a band visits only the triangles that
    reach it, in the order a sequential pass would."""
    n = tri_px.shape[0]
    bands = (height + BAND - 1) // BAND
    lo = np.empty(n, np.int64)
    hi = np.empty(n, np.int64)
    count = np.zeros(bands + 1, np.int64)
    for k in range(n):
        ymin = min(tri_px[k, 0, 1], tri_px[k, 1, 1], tri_px[k, 2, 1]) - pad
        ymax = max(tri_px[k, 0, 1], tri_px[k, 1, 1], tri_px[k, 2, 1]) + pad
        if not (ymax >= 0.0 and ymin <= height - 1.0):  # also drops NaN
            lo[k] = 1
            hi[k] = 0
            continue
        lo[k] = max(int(np.ceil(ymin)), 0) // BAND
        hi[k] = min(int(np.floor(ymax)), height - 1) // BAND
        for b in range(lo[k], hi[k] + 1):
            count[b + 1] += 1
    for b in range(bands):
        count[b + 1] += count[b]
    order = np.empty(count[bands], np.int64)
    fill = count[:bands].copy()
    for k in range(n):
        for b in range(lo[k], hi[k] + 1):
            order[fill[b]] = k
            fill[b] += 1
    return count, order


@inline
def _triangle_in_band(tri_px, k, row0, row1, width, pad):
    """Corners of triangle k and its texel bounding box (grown by ``pad``) within rows
    row0..row1; ``ok`` is False when it misses the band or has no area."""
    x0 = tri_px[k, 0, 0]
    y0 = tri_px[k, 0, 1]
    x1 = tri_px[k, 1, 0]
    y1 = tri_px[k, 1, 1]
    x2 = tri_px[k, 2, 0]
    y2 = tri_px[k, 2, 1]
    ymin = max(int(np.ceil(min(y0, y1, y2) - pad)), row0)
    ymax = min(int(np.floor(max(y0, y1, y2) + pad)), row1)
    xmin = max(int(np.ceil(min(x0, x1, x2) - pad)), 0)
    xmax = min(int(np.floor(max(x0, x1, x2) + pad)), width - 1)
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    ok = ymin <= ymax and xmin <= xmax and abs(area) >= PIXEL_AREA
    return ok, x0, y0, x1, y1, x2, y2, area, xmin, xmax, ymin, ymax


@inline
def _ring_texel(x, y, x0, y0, x1, y1, x2, y2):
    """(squared distance, barycentrics) of the closest point on a triangle's boundary."""
    d01, u01 = closest_on_segment(x, y, x0, y0, x1, y1)
    d12, u12 = closest_on_segment(x, y, x1, y1, x2, y2)
    d20, u20 = closest_on_segment(x, y, x2, y2, x0, y0)
    d = d01
    b0 = 1.0 - u01
    b1 = u01
    b2 = 0.0
    if d12 < d:
        d = d12
        b0 = 0.0
        b1 = 1.0 - u12
        b2 = u12
    if d20 < d:
        d = d20
        b0 = u20
        b1 = 0.0
        b2 = 1.0 - u20
    return d, b0, b1, b2


@parallel
def sweep(mode, tri_px, height, width, pad, radius, inside, tri_id, bary, dist2, count):
    """One band sweep (see the module) doing ``mode`` at each texel within ``pad`` of a triangle:

    - ``COVER``: texel centres inside a triangle (within ``EDGE_SLACK``) get its id in ``tri_id``
      and barycentrics in ``bary``; a texel on a shared edge goes to the first triangle (in
      index order) that claims it;
    - ``RING``: uncovered texels (``inside`` False) within ``radius`` texels of a triangle take
      the barycentrics of the closest point on its boundary (``dist2``: the squared distance so
      far); the nearest triangle wins, ties go to the lower index;
    - ``COUNT``: ``count`` += 1 where the centre is strictly inside (``STRICTLY_INSIDE``: a centre
      on a shared edge belongs to neither, so neighbours never count twice).
    """
    start, order = _bin_bands(tri_px, height, pad)
    bands = (height + BAND - 1) // BAND
    r2 = radius * radius
    for band in prange(bands):
        row0 = band * BAND
        row1 = min(row0 + BAND, height) - 1
        for j in range(start[band], start[band + 1]):
            k = order[j]
            ok, x0, y0, x1, y1, x2, y2, area, xmin, xmax, ymin, ymax = _triangle_in_band(tri_px, k, row0, row1, width, pad)
            if not ok:
                continue
            inv = 1.0 / area
            for y in range(ymin, ymax + 1):
                for x in range(xmin, xmax + 1):
                    if mode == COVER:
                        if tri_id[y, x] >= 0:
                            continue
                        l0, l1, l2 = barycentric(x, y, x0, y0, x1, y1, x2, y2, inv)
                        if l0 >= -EDGE_SLACK and l1 >= -EDGE_SLACK and l2 >= -EDGE_SLACK:
                            tri_id[y, x] = k
                            bary[y, x, 0] = l0
                            bary[y, x, 1] = l1
                            bary[y, x, 2] = l2
                    elif mode == RING:
                        if inside[y, x]:
                            continue
                        d, b0, b1, b2 = _ring_texel(x, y, x0, y0, x1, y1, x2, y2)
                        if d <= r2 and d < dist2[y, x]:
                            dist2[y, x] = d
                            tri_id[y, x] = k
                            bary[y, x, 0] = b0
                            bary[y, x, 1] = b1
                            bary[y, x, 2] = b2
                    else:
                        l0, l1, l2 = barycentric(x, y, x0, y0, x1, y1, x2, y2, inv)
                        if l0 > STRICTLY_INSIDE and l1 > STRICTLY_INSIDE and l2 > STRICTLY_INSIDE:
                            count[y, x] += 1
