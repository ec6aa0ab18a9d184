"""Per-triangle figures of (t, 3, 2) float64 triangles, and welding a per-corner UV map
(``src/triangles.cpp``; ``usdmorph/triangles.py`` is the face: the same bits as its numpy
expressions, tested)."""

from __future__ import annotations

import numpy as np

from . import _c, _native


def signed_areas(t):
    """(t,) signed areas, positive for counter-clockwise corners."""
    out = np.empty(len(t))
    _native.signed_areas(_c(t), out)
    return out


def degenerate(t, k_area, k_noise):
    """(t,) bool: twice the area at most ``k_area`` times the longest edge squared plus
    ``k_noise`` times the longest edge."""
    out = np.empty(len(t), dtype=np.bool_)
    _native.degenerate(_c(t), float(k_area), float(k_noise), out)
    return out


def weld(points, st):
    """(values (k, 2), corner_index (n,)): corners (their mesh point ``points`` (n,) int64 >= 0,
    their ``st`` (n, 2) float64) counted into their points in file order, each point's few
    corners sorted by (s, t) (stable), equal neighbours merged into one value; linear time."""
    values = np.empty((len(points), 2))
    corner_index = np.empty(len(points), dtype=np.int64)
    groups = _native.weld(_c(points), _c(st), values, corner_index)
    return values[:groups].copy(), corner_index
