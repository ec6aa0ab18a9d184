"""UV <-> pixel conventions and triangle rasterisation into a texel grid.

Convention (docs/conventions.md): ``st`` (0, 0) is the image's bottom-left corner; texel
(x, y) with y counted from the top row of a W x H image has its centre at
s = (x + 0.5) / W, t = 1 - (y + 0.5) / H.  In continuous pixel coordinates (texel centres on
integers) that is  px = s * W - 0.5,  py = (1 - t) * H - 0.5.
"""

from __future__ import annotations

import numba
import numpy as np

from .tolerances import EDGE_SLACK, PIXEL_AREA, STRICTLY_INSIDE


def uv_to_pixel(st: np.ndarray, width: int, height: int) -> np.ndarray:
    """(k, 2) st -> (k, 2) continuous pixel coords (x right, y down, texel centres on integers)."""
    st = np.asarray(st, dtype=np.float64)
    out = np.empty_like(st)
    out[..., 0] = st[..., 0] * width - 0.5
    out[..., 1] = (1.0 - st[..., 1]) * height - 0.5
    return out


def pixel_to_uv(px: np.ndarray, width: int, height: int) -> np.ndarray:
    """Inverse of :func:`uv_to_pixel`."""
    px = np.asarray(px, dtype=np.float64)
    out = np.empty_like(px)
    out[..., 0] = (px[..., 0] + 0.5) / width
    out[..., 1] = 1.0 - (px[..., 1] + 0.5) / height
    return out


def texel_centres(width: int, height: int) -> np.ndarray:
    """(height, width, 2) float64: the st of every texel centre."""
    x = (np.arange(width) + 0.5) / width
    t = 1.0 - (np.arange(height) + 0.5) / height
    s_grid, t_grid = np.meshgrid(x, t)
    return np.stack([s_grid, t_grid], axis=-1)


BAND = 32  # rows per parallel band


@numba.njit(cache=True, nogil=True)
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


@numba.njit(cache=True, nogil=True, inline="always")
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


@numba.njit(cache=True, nogil=True, inline="always")
def _barycentric(x, y, x0, y0, x1, y1, x2, y2, inv):
    """Barycentric coordinates of (x, y) in a triangle, ``inv`` = 1 / twice its signed area
    (thesis eq. 3.10)."""
    l0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) * inv
    l1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) * inv
    return l0, l1, 1.0 - l0 - l1


@numba.njit(cache=True, nogil=True, parallel=True)
def _cover(tri_px, height, width, tri_id, bary):
    """Exact coverage: texel centres inside a triangle get its id and barycentrics.

    A texel on a shared edge goes to the first triangle (in index order) that claims it. Rows
    are split into bands run in parallel; each band visits the triangles in index order, so
    the result is the same as one sequential pass, whatever the thread count.
    """
    start, order = _bin_bands(tri_px, height, EDGE_SLACK)
    bands = (height + BAND - 1) // BAND
    for band in numba.prange(bands):
        row0 = band * BAND
        row1 = min(row0 + BAND, height) - 1
        for j in range(start[band], start[band + 1]):
            k = order[j]
            ok, x0, y0, x1, y1, x2, y2, area, xmin, xmax, ymin, ymax = _triangle_in_band(tri_px, k, row0, row1, width, EDGE_SLACK)
            if not ok:
                continue
            inv = 1.0 / area
            for y in range(ymin, ymax + 1):
                for x in range(xmin, xmax + 1):
                    if tri_id[y, x] >= 0:
                        continue
                    l0, l1, l2 = _barycentric(x, y, x0, y0, x1, y1, x2, y2, inv)
                    if l0 >= -EDGE_SLACK and l1 >= -EDGE_SLACK and l2 >= -EDGE_SLACK:
                        tri_id[y, x] = k
                        bary[y, x, 0] = l0
                        bary[y, x, 1] = l1
                        bary[y, x, 2] = l2


@numba.njit(cache=True, nogil=True)
def _closest_on_segment(px, py, ax, ay, bx, by):
    dx = bx - ax
    dy = by - ay
    den = dx * dx + dy * dy
    u = 0.0
    if den > 0.0:
        u = ((px - ax) * dx + (py - ay) * dy) / den
        u = min(max(u, 0.0), 1.0)
    cx = ax + u * dx
    cy = ay + u * dy
    return (px - cx) * (px - cx) + (py - cy) * (py - cy), u


@numba.njit(cache=True, nogil=True, parallel=True)
def _ring(tri_px, height, width, radius, inside, tri_id, bary, dist2):
    """Gutter ring: uncovered texels within ``radius`` texels of a triangle take the
    barycentrics of the closest point on its boundary, so lookups that straddle an island's
    border read the border's colour rather than whatever lies outside the island. Banded and
    ordered like :func:`_cover`: the nearest triangle wins, ties go to the lower index."""
    r2 = radius * radius
    start, order = _bin_bands(tri_px, height, radius)
    bands = (height + BAND - 1) // BAND
    for band in numba.prange(bands):
        row0 = band * BAND
        row1 = min(row0 + BAND, height) - 1
        for j in range(start[band], start[band + 1]):
            k = order[j]
            ok, x0, y0, x1, y1, x2, y2, _area, xmin, xmax, ymin, ymax = _triangle_in_band(tri_px, k, row0, row1, width, radius)
            if not ok:
                continue
            for y in range(ymin, ymax + 1):
                for x in range(xmin, xmax + 1):
                    if inside[y, x]:
                        continue
                    d01, u01 = _closest_on_segment(x, y, x0, y0, x1, y1)
                    d12, u12 = _closest_on_segment(x, y, x1, y1, x2, y2)
                    d20, u20 = _closest_on_segment(x, y, x2, y2, x0, y0)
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
                    if d <= r2 and d < dist2[y, x]:
                        dist2[y, x] = d
                        tri_id[y, x] = k
                        bary[y, x, 0] = b0
                        bary[y, x, 1] = b1
                        bary[y, x, 2] = b2


def rasterize(tri_st: np.ndarray, width: int, height: int, ring: float = 2.0):
    """Rasterise triangles given in st into a ``height x width`` texel grid.

    tri_st : (t, 3, 2) float64, the triangles' corners in st.
    Returns ``(tri_id, bary, inside)``: tri_id (h, w) int32, -1 where no triangle is near;
    bary (h, w, 3) float32, barycentric coordinates in that triangle (clamped to its boundary
    for ring texels); inside (h, w) bool, True where the texel centre lies in the triangle.
    """
    tri_px = uv_to_pixel(np.ascontiguousarray(tri_st, dtype=np.float64).reshape(-1, 2), width, height)
    tri_px = np.ascontiguousarray(tri_px.reshape(-1, 3, 2))
    tri_id = np.full((height, width), -1, dtype=np.int32)
    bary = np.zeros((height, width, 3), dtype=np.float32)
    _cover(tri_px, height, width, tri_id, bary)
    inside = tri_id >= 0
    if ring > 0:
        dist2 = np.full((height, width), np.inf, dtype=np.float32)  # squared distance of ring texels
        _ring(tri_px, height, width, float(ring), inside, tri_id, bary, dist2)
    return tri_id, bary, inside


@numba.njit(cache=True, nogil=True, parallel=True)
def _count(tri_px, height, width, count):
    """How many triangles cover each texel centre strictly inside them (a centre on a shared
    edge belongs to neither, so neighbours never count twice). Banded like :func:`_cover`."""
    start, order = _bin_bands(tri_px, height, 0.0)
    bands = (height + BAND - 1) // BAND
    for band in numba.prange(bands):
        row0 = band * BAND
        row1 = min(row0 + BAND, height) - 1
        for j in range(start[band], start[band + 1]):
            k = order[j]
            ok, x0, y0, x1, y1, x2, y2, area, xmin, xmax, ymin, ymax = _triangle_in_band(tri_px, k, row0, row1, width, 0.0)
            if not ok:
                continue
            inv = 1.0 / area
            for y in range(ymin, ymax + 1):
                for x in range(xmin, xmax + 1):
                    l0, l1, l2 = _barycentric(x, y, x0, y0, x1, y1, x2, y2, inv)
                    if l0 > STRICTLY_INSIDE and l1 > STRICTLY_INSIDE and l2 > STRICTLY_INSIDE:
                        count[y, x] += 1


def coverage_count(tri_st: np.ndarray, width: int, height: int) -> np.ndarray:
    """(h, w) int32: the number of triangles (given in st) over each texel centre."""
    tri_px = uv_to_pixel(np.ascontiguousarray(tri_st, dtype=np.float64).reshape(-1, 2), width, height)
    count = np.zeros((height, width), dtype=np.int32)
    _count(np.ascontiguousarray(tri_px.reshape(-1, 3, 2)), height, width, count)
    return count
