"""UV <-> pixel conventions and triangle rasterisation into a texel grid.

Convention (docs/conventions.md): ``st`` (0, 0) is the image's bottom-left corner; texel
(x, y) with y counted from the top row of a W x H image has its centre at
s = (x + 0.5) / W, t = 1 - (y + 0.5) / H.  In continuous pixel coordinates (texel centres on
integers) that is  px = s * W - 0.5,  py = (1 - t) * H - 0.5.
"""

from __future__ import annotations

import numpy as np

from ._kernels import raster as _k
from .tolerances import EDGE_SLACK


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
    none_b, none_f, none_i = np.zeros((1, 1), np.bool_), np.zeros((1, 1), np.float32), np.zeros((1, 1), np.int32)
    _k.sweep(_k.COVER, tri_px, height, width, EDGE_SLACK, 0.0, none_b, tri_id, bary, none_f, none_i)
    inside = tri_id >= 0
    if ring > 0:
        dist2 = np.full((height, width), np.inf, dtype=np.float32)  # squared distance of ring texels
        _k.sweep(_k.RING, tri_px, height, width, float(ring), float(ring), inside, tri_id, bary, dist2, none_i)
    return tri_id, bary, inside


def coverage_count(tri_st: np.ndarray, width: int, height: int) -> np.ndarray:
    """(h, w) int32: the number of triangles (given in st) over each texel centre."""
    tri_px = uv_to_pixel(np.ascontiguousarray(tri_st, dtype=np.float64).reshape(-1, 2), width, height)
    count = np.zeros((height, width), dtype=np.int32)
    _k.sweep(_k.COUNT, np.ascontiguousarray(tri_px.reshape(-1, 3, 2)), height, width, 0.0, 0.0, np.zeros((1, 1), np.bool_),
             np.zeros((1, 1), np.int32), np.zeros((1, 1, 3), np.float32), np.zeros((1, 1), np.float32), count)
    return count
