"""Seam-aware gutters: the texels just outside a chart show the surface beyond its seam.

A seam of the shared map is a mesh edge whose two triangles use different ``st`` values on it.
On the surface the chart A on one side continues into chart B on the other; in the texture they
lie apart, with a gutter round each. A filter (bilinear, bicubic, and every MIP level a renderer
averages) that looks up a point on the seam reads gutter texels too. If the gutter repeats A's
border colour, the two sides disagree by the texture's change over the filter's reach; if it
shows what B shows at the same surface points, they agree.

So each gutter texel g near a seam edge e of chart A is carried across e by the similarity that
lays A's copy of e onto B's copy (mirrored when B is the mirror image of A there), to a point
S(g) inside chart B; g takes the shared-map triangle of B under S(g) and its barycentric
coordinates there, and is then warped like any texel inside a chart. Each gutter texel belongs
to the chart whose seam is nearest (halfway across the gap to the next chart); texels beyond
``reach`` or near open borders keep the raster's ring and the dilation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from ..tolerances import PIXEL_AREA, SEAM_EDGE_LENGTH2, SEAM_SLACK
from ..triangles import islands


@dataclass(frozen=True)
class Seams:
    """Directed seam edges of a shared map (each seam once from either side).

    tri_a, tri_b : (e,) int64, the triangle the gutter belongs to and the one across the seam.
    a : (e, 2) int64, local corners (0-2) of the edge's two mesh points in ``tri_a``;
    b : (e, 2) int64, the same two points' local corners in ``tri_b``.
    chart : (t,) int64, chart (island) of every triangle of the shared map.
    """

    tri_a: np.ndarray
    tri_b: np.ndarray
    a: np.ndarray
    b: np.ndarray
    chart: np.ndarray

    def __len__(self) -> int:
        return len(self.tri_a)


def find_seams(tri_points: np.ndarray, tri_values: np.ndarray) -> Seams:
    """The seams of a shared map.

    tri_points : (t, 3) int, mesh point of each triangle corner; tri_values : (t, 3) int, its
    shared-map value. An edge with more than two triangles (non-manifold) is not a seam.
    """
    tri_points = np.asarray(tri_points, dtype=np.int64)
    tri_values = np.asarray(tri_values, dtype=np.int64)
    t = len(tri_points)
    _n, chart = islands(tri_values) if t else (0, np.zeros(0, np.int64))
    empty = np.zeros(0, np.int64)
    if t == 0:
        return Seams(empty, empty, np.zeros((0, 2), np.int64), np.zeros((0, 2), np.int64), chart)
    local = np.array([[0, 1], [1, 2], [2, 0]])
    tri = np.repeat(np.arange(t), 3)
    li = np.tile(local[:, 0], t)
    lj = np.tile(local[:, 1], t)
    p, q = tri_points[tri, li], tri_points[tri, lj]
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    key = lo * (int(tri_points.max()) + 1) + hi
    order = np.argsort(key, kind="stable")
    k = key[order]
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    count = np.diff(np.r_[start, len(k)])
    pair = start[count == 2]
    e0, e1 = order[pair], order[pair + 1]
    # the local corner of the lower and the higher mesh point in each of the two triangles
    def ends(e):
        lower = np.where(p[e] == lo[e], li[e], lj[e])
        upper = np.where(p[e] == lo[e], lj[e], li[e])
        return lower, upper

    l0, u0 = ends(e0)
    l1, u1 = ends(e1)
    t0, t1 = tri[e0], tri[e1]
    seam = (tri_values[t0, l0] != tri_values[t1, l1]) | (tri_values[t0, u0] != tri_values[t1, u1])
    t0, t1, l0, u0, l1, u1 = t0[seam], t1[seam], l0[seam], u0[seam], l1[seam], u1[seam]
    a = np.concatenate([np.stack([l0, u0], 1), np.stack([l1, u1], 1)])
    b = np.concatenate([np.stack([l1, u1], 1), np.stack([l0, u0], 1)])
    return Seams(tri_a=np.concatenate([t0, t1]), tri_b=np.concatenate([t1, t0]), a=a, b=b, chart=chart)


@numba.njit(cache=True, nogil=True, inline="always")
def _bary(x, y, tri_px, k):
    x0, y0 = tri_px[k, 0, 0], tri_px[k, 0, 1]
    x1, y1 = tri_px[k, 1, 0], tri_px[k, 1, 1]
    x2, y2 = tri_px[k, 2, 0], tri_px[k, 2, 1]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    if abs(area) < PIXEL_AREA:
        return False, 0.0, 0.0, 0.0
    inv = 1.0 / area
    l0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) * inv
    l1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) * inv
    return True, l0, l1, 1.0 - l0 - l1


@numba.njit(cache=True, nogil=True)
def _continue(tri_px, tri_a, tri_b, a, b, chart, inside, tri_id, bary, reach):
    """Give the gutter texels within ``reach`` texels of a seam the triangle and barycentrics
    of the point across the seam (see the module docstring). Sequential over seam edges, so
    the result does not depend on the thread count; ties go to the earlier edge."""
    h, w = inside.shape
    best = np.full((h, w), np.inf)
    for e in range(len(tri_a)):
        ka = tri_a[e]
        kb = tri_b[e]
        ax0, ay0 = tri_px[ka, a[e, 0], 0], tri_px[ka, a[e, 0], 1]
        ax1, ay1 = tri_px[ka, a[e, 1], 0], tri_px[ka, a[e, 1], 1]
        third = 3 - a[e, 0] - a[e, 1]
        ax2, ay2 = tri_px[ka, third, 0], tri_px[ka, third, 1]
        bx0, by0 = tri_px[kb, b[e, 0], 0], tri_px[kb, b[e, 0], 1]
        bx1, by1 = tri_px[kb, b[e, 1], 0], tri_px[kb, b[e, 1], 1]
        third_b = 3 - b[e, 0] - b[e, 1]
        bx2, by2 = tri_px[kb, third_b, 0], tri_px[kb, third_b, 1]
        dax, day = ax1 - ax0, ay1 - ay0
        dbx, dby = bx1 - bx0, by1 - by0
        la = dax * dax + day * day
        if la < SEAM_EDGE_LENGTH2 or dbx * dbx + dby * dby < SEAM_EDGE_LENGTH2:
            continue
        side_a = dax * (ay2 - ay0) - day * (ax2 - ax0)  # which side of the edge A lies on
        side_b = dbx * (by2 - by0) - dby * (bx2 - bx0)
        if side_a == 0.0 or side_b == 0.0:
            continue
        # S(z) = b0 + r (z - a0), or b0 + r conj(z - a0) when B is A's mirror image across e;
        # either way S(a1) = b1, and the outside of A lands inside B
        mirror = (side_a > 0) == (side_b > 0)
        if mirror:  # r = (b1 - b0) / conj(a1 - a0)
            rr = (dbx * dax - dby * day) / la
            ri = (dby * dax + dbx * day) / la
        else:  # r = (b1 - b0) / (a1 - a0)
            rr = (dbx * dax + dby * day) / la
            ri = (dby * dax - dbx * day) / la
        xmin = max(int(np.ceil(min(ax0, ax1) - reach)), 0)
        xmax = min(int(np.floor(max(ax0, ax1) + reach)), w - 1)
        ymin = max(int(np.ceil(min(ay0, ay1) - reach)), 0)
        ymax = min(int(np.floor(max(ay0, ay1) + reach)), h - 1)
        r2 = reach * reach
        for y in range(ymin, ymax + 1):
            for x in range(xmin, xmax + 1):
                if inside[y, x]:
                    continue
                gx = x - ax0
                gy = y - ay0
                if (dax * gy - day * gx) * side_a > 0:  # on A's own side of the edge
                    continue
                u = min(max((gx * dax + gy * day) / la, 0.0), 1.0)
                ex = gx - u * dax
                ey = gy - u * day
                d = ex * ex + ey * ey
                if d > r2 or d >= best[y, x]:
                    continue
                if mirror:
                    gy = -gy
                qx = bx0 + rr * gx - ri * gy
                qy = by0 + ri * gx + rr * gy
                # the triangle under S(g): the one across the seam, else the one covering the
                # texel there if it is in the same chart, else the one across, clamped
                ok, l0, l1, l2 = _bary(qx, qy, tri_px, kb)
                k = kb
                if not (ok and l0 >= -SEAM_SLACK and l1 >= -SEAM_SLACK and l2 >= -SEAM_SLACK):
                    ix = int(np.floor(qx + 0.5))
                    iy = int(np.floor(qy + 0.5))
                    found = False
                    if 0 <= ix < w and 0 <= iy < h and inside[iy, ix]:
                        kk = tri_id[iy, ix]
                        if chart[kk] == chart[kb]:
                            ok2, m0, m1, m2 = _bary(qx, qy, tri_px, kk)
                            if ok2:
                                k, l0, l1, l2, found = kk, m0, m1, m2, True
                    if not found:
                        if not ok:
                            continue
                        l0 = max(l0, 0.0)
                        l1 = max(l1, 0.0)
                        l2 = max(l2, 0.0)
                        s = l0 + l1 + l2
                        if s <= 0.0:
                            continue
                        l0, l1, l2 = l0 / s, l1 / s, l2 / s
                best[y, x] = d
                tri_id[y, x] = k
                bary[y, x, 0] = l0
                bary[y, x, 1] = l1
                bary[y, x, 2] = l2
    return best


def continue_across(tri_px: np.ndarray, seams: Seams, inside: np.ndarray, tri_id: np.ndarray, bary: np.ndarray,
                    reach: float) -> np.ndarray:
    """Fill ``tri_id`` / ``bary`` (h, w) in place for gutter texels within ``reach`` texels of
    a seam (``tri_px`` (t, 3, 2): the shared-map triangles in pixel coordinates). Returns the
    (h, w) bool mask of texels it filled."""
    if len(seams) == 0 or reach <= 0:
        return np.zeros(inside.shape, dtype=bool)
    best = _continue(np.ascontiguousarray(tri_px, dtype=np.float64), seams.tri_a, seams.tri_b,
                     np.ascontiguousarray(seams.a), np.ascontiguousarray(seams.b), seams.chart,
                     inside, tri_id, bary, float(reach))
    return np.isfinite(best)
