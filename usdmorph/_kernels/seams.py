"""The seam sweep: gutter texels near a seam take the point across it (``warp/seams.py`` is its
face and says why)."""

from __future__ import annotations

import numpy as np

from ..tolerances import SEAM_EDGE_LENGTH2, SEAM_SLACK
from ._jit import kernel
from .geometry import barycentric_in, closest_on_segment


@kernel
def continue_across(tri_px, tri_a, tri_b, a, b, chart, inside, tri_id, bary, reach):
    """Give the gutter texels within ``reach`` texels of a seam the triangle and barycentrics
    of the point across the seam (see ``warp/seams.py``). Sequential over seam edges, so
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
                d, _u = closest_on_segment(x, y, ax0, ay0, ax1, ay1)
                if d > r2 or d >= best[y, x]:
                    continue
                if mirror:
                    gy = -gy
                qx = bx0 + rr * gx - ri * gy
                qy = by0 + ri * gx + rr * gy
                # the triangle under S(g): the one across the seam, else the one covering the
                # texel there if it is in the same chart, else the one across, clamped
                ok, l0, l1, l2 = barycentric_in(qx, qy, tri_px, kb)
                k = kb
                if not (ok and l0 >= -SEAM_SLACK and l1 >= -SEAM_SLACK and l2 >= -SEAM_SLACK):
                    ix = int(np.floor(qx + 0.5))
                    iy = int(np.floor(qy + 0.5))
                    found = False
                    if 0 <= ix < w and 0 <= iy < h and inside[iy, ix]:
                        kk = tri_id[iy, ix]
                        if chart[kk] == chart[kb]:
                            ok2, m0, m1, m2 = barycentric_in(qx, qy, tri_px, kk)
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
