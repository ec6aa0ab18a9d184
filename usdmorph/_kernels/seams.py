"""The seam sweep: gutter texels near a seam take the point across it (``src/seams.cpp``;
``warp/seams.py`` is the face and says why)."""

from __future__ import annotations

import numpy as np

from ..tolerances import PIXEL_AREA, SEAM_EDGE_LENGTH2, SEAM_SLACK
from . import _c, _native


def continue_across(tri_px, tri_a, tri_b, a, b, chart, inside, tri_id, bary, reach):
    """Give the gutter texels (``inside`` (h, w) bool False) within ``reach`` texels of a seam
    (edges ``tri_a``/``tri_b`` (e,) int64, local corners ``a``/``b`` (e, 2) int64, ``chart``
    (t,) int64) the triangle and barycentrics of the point across it, in ``tri_id`` and
    ``bary``. Sequential over seam edges (ties go to the earlier edge). Returns (h, w) float64:
    each texel's squared distance to its seam, infinity where none took it."""
    best = np.empty(inside.shape)
    _native.continue_across(_c(tri_px), _c(tri_a), _c(tri_b), _c(a), _c(b), _c(chart), _c(inside), tri_id, bary, float(reach), best,
                            PIXEL_AREA, SEAM_EDGE_LENGTH2, SEAM_SLACK)
    return best
