"""Triangles into a texel grid: exact coverage, the gutter ring, the overlap count, in one band
sweep (``src/raster.cpp``; ``usdmorph/raster.py`` is the face). Rows are split into bands of 32
run in parallel, each visiting the triangles that reach it in index order, so the result is the
same as one sequential pass, whatever the thread count."""

from __future__ import annotations

from ..tolerances import EDGE_SLACK, PIXEL_AREA, STRICTLY_INSIDE
from . import _c, _native, thread_count

COVER, RING, COUNT = 0, 1, 2  # what ``sweep`` does to each texel near a triangle


def sweep(mode, tri_px, height, width, pad, radius, inside, tri_id, bary, dist2, count):
    """One band sweep doing ``mode`` at each texel within ``pad`` of a triangle (``tri_px``
    (t, 3, 2) float64, continuous pixels):

    - ``COVER``: texel centres inside a triangle (within ``EDGE_SLACK``) get its id in ``tri_id``
      (h, w) int32 and barycentrics in ``bary`` (h, w, 3) float32; a texel on a shared edge goes
      to the first triangle (in index order) that claims it;
    - ``RING``: uncovered texels (``inside`` (h, w) bool False) within ``radius`` texels of a
      triangle take the barycentrics of the closest point on its boundary (``dist2`` (h, w)
      float32: the squared distance so far); the nearest triangle wins, ties the lower index;
    - ``COUNT``: ``count`` (h, w) int32 += 1 where the centre is strictly inside
      (``STRICTLY_INSIDE``: a centre on a shared edge belongs to neither).
    """
    _native.sweep(thread_count(), mode, _c(tri_px), height, width, pad, radius, _c(inside), tri_id, bary, dist2, count,
                  EDGE_SLACK, PIXEL_AREA, STRICTLY_INSIDE)
