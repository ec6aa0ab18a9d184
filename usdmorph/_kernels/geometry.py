"""The small formulas the raster, the seams and the normals share, inlined where they are used."""

from __future__ import annotations

import numpy as np

from ..tolerances import PIXEL_AREA, ZERO_LENGTH
from ._jit import inline


@inline
def barycentric(x, y, x0, y0, x1, y1, x2, y2, inv):
    """Barycentric coordinates of (x, y) in a triangle, ``inv`` = 1 / twice its signed area
    (thesis eq. 3.10)."""
    l0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) * inv
    l1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) * inv
    return l0, l1, 1.0 - l0 - l1


@inline
def barycentric_in(x, y, tri_px, k):
    """(ok, l0, l1, l2) of (x, y) in triangle k of ``tri_px`` (t, 3, 2); ``ok`` is False for a
    triangle of less than ``PIXEL_AREA``, whose coordinates are then 0."""
    x0, y0 = tri_px[k, 0, 0], tri_px[k, 0, 1]
    x1, y1 = tri_px[k, 1, 0], tri_px[k, 1, 1]
    x2, y2 = tri_px[k, 2, 0], tri_px[k, 2, 1]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    if abs(area) < PIXEL_AREA:
        return False, 0.0, 0.0, 0.0
    l0, l1, l2 = barycentric(x, y, x0, y0, x1, y1, x2, y2, 1.0 / area)
    return True, l0, l1, l2


@inline
def closest_on_segment(px, py, ax, ay, bx, by):
    """(squared distance, u): the point a + u (b - a), u in [0, 1], of segment ab closest to p."""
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


@inline
def st_to_pixel(s, t, width, height):
    """``raster.uv_to_pixel`` for one point: continuous pixel (x right, y down, texel centres on
    integers) of ``st`` (0, 0 bottom-left) in a ``width`` x ``height`` image."""
    return s * width - 0.5, (1.0 - t) * height - 0.5


@inline
def unit_or_z(x, y, z):
    """(x, y, z) made unit length, else (0, 0, 1) when it has none (``ZERO_LENGTH``)."""
    norm = np.sqrt(x * x + y * y + z * z)
    if norm > ZERO_LENGTH:
        return x / norm, y / norm, z / norm
    return 0.0, 0.0, 1.0
