"""Re-sampling a texture through the shared UV map (inverse mapping, thesis eq. 3.10-3.11).

For every texel of the output image: the shared-map triangle K that covers it and the
barycentric coordinates there (``raster.rasterize``), the same barycentric point of the
input-map triangle J, and a filtered lookup of the input texture at that point. Texels no
triangle covers are filled from the nearest covered texel (the gutter).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from .raster import rasterize

FILTERS = ("bilinear", "nearest")
WRAP_MODES = ("repeat", "clamp", "mirror", "black")
_WRAP_CODE = {m: i for i, m in enumerate(WRAP_MODES)}


@dataclass(frozen=True)
class Coverage:
    """Where each output texel lands in the shared map (computed once, used for every texture).

    tri_id (h, w) int32, -1 for gutter; bary (h, w, 3) float32; inside (h, w) bool;
    nearest (2, h, w) int index of the nearest texel with a triangle, for the gutter fill.
    """

    tri_id: np.ndarray
    bary: np.ndarray
    inside: np.ndarray
    nearest: tuple[np.ndarray, np.ndarray] | None

    @property
    def shape(self) -> tuple[int, int]:
        return self.tri_id.shape  # type: ignore[return-value]

    @property
    def covered_fraction(self) -> float:
        return float(self.inside.mean())


def set_threads(count: int) -> None:
    """Cap the compiled kernels' thread pool (0: leave numba's default, all cores)."""
    if count:
        numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))


def compute_coverage(shared_tri_st: np.ndarray, size: tuple[int, int], ring: float = 2.0) -> Coverage:
    """Rasterise the shared map once. ``size`` is (width, height)."""
    width, height = size
    tri_id, bary, inside = rasterize(shared_tri_st, width, height, ring=ring)
    hit = tri_id >= 0
    nearest = None
    if not hit.all() and hit.any():
        idx = ndimage.distance_transform_edt(~hit, return_distances=False, return_indices=True)
        nearest = (idx[0], idx[1])
    return Coverage(tri_id=tri_id, bary=bary, inside=inside, nearest=nearest)


@numba.njit(cache=True, nogil=True, inline="always")
def _wrap(i, n, mode):
    # returns -1 for 'black' outside
    if mode == 0:  # repeat
        i = i % n
        return i + n if i < 0 else i
    if mode == 1:  # clamp
        return min(max(i, 0), n - 1)
    if mode == 2:  # mirror
        period = 2 * n
        i = i % period
        if i < 0:
            i += period
        return i if i < n else period - 1 - i
    if i < 0 or i >= n:
        return -1
    return i


@numba.njit(cache=True, nogil=True, parallel=True)
def _sample(tri_id, bary, src_tri_st, texture, wrap_s, wrap_t, nearest_filter, out):
    h, w = tri_id.shape
    th, tw, ch = texture.shape
    for y in numba.prange(h):
        for x in range(w):
            k = tri_id[y, x]
            if k < 0:
                continue
            # the same barycentric point of the input triangle (eq. 3.11)
            s = bary[y, x, 0] * src_tri_st[k, 0, 0] + bary[y, x, 1] * src_tri_st[k, 1, 0] + bary[y, x, 2] * src_tri_st[k, 2, 0]
            t = bary[y, x, 0] * src_tri_st[k, 0, 1] + bary[y, x, 1] * src_tri_st[k, 1, 1] + bary[y, x, 2] * src_tri_st[k, 2, 1]
            px = s * tw - 0.5
            py = (1.0 - t) * th - 0.5
            if nearest_filter:
                ix = _wrap(int(np.floor(px + 0.5)), tw, wrap_s)
                iy = _wrap(int(np.floor(py + 0.5)), th, wrap_t)
                for c in range(ch):
                    out[y, x, c] = texture[iy, ix, c] if (ix >= 0 and iy >= 0) else 0.0
                continue
            fx = np.floor(px)
            fy = np.floor(py)
            ax = px - fx
            ay = py - fy
            x0 = _wrap(int(fx), tw, wrap_s)
            x1 = _wrap(int(fx) + 1, tw, wrap_s)
            y0 = _wrap(int(fy), th, wrap_t)
            y1 = _wrap(int(fy) + 1, th, wrap_t)
            for c in range(ch):
                v00 = texture[y0, x0, c] if (x0 >= 0 and y0 >= 0) else 0.0
                v10 = texture[y0, x1, c] if (x1 >= 0 and y0 >= 0) else 0.0
                v01 = texture[y1, x0, c] if (x0 >= 0 and y1 >= 0) else 0.0
                v11 = texture[y1, x1, c] if (x1 >= 0 and y1 >= 0) else 0.0
                top = v00 + (v10 - v00) * ax
                bot = v01 + (v11 - v01) * ax
                out[y, x, c] = top + (bot - top) * ay


def warp_texture(
    texture: np.ndarray,
    coverage: Coverage,
    input_tri_st: np.ndarray,
    wrap: tuple[str, str] = ("repeat", "repeat"),
    filter: str = "bilinear",
) -> np.ndarray:
    """Re-sample ``texture`` from its own UV map into the shared map.

    texture : (th, tw, ch) float32 scene-linear, rows from the top.
    input_tri_st : (t, 3, 2) float64, the triangles in the texture's own map, in the same
    order as the shared-map triangles ``coverage`` was computed from.
    Returns (h, w, ch) float32 with every texel defined (gutter filled).
    """
    if filter not in FILTERS:
        raise ValueError(f"unknown filter {filter!r}; choose from {', '.join(FILTERS)}")
    h, w = coverage.shape
    tex = np.ascontiguousarray(texture, dtype=np.float32)
    out = np.zeros((h, w, tex.shape[2]), dtype=np.float32)
    _sample(
        coverage.tri_id,
        coverage.bary,
        np.ascontiguousarray(input_tri_st, dtype=np.float64),
        tex,
        _WRAP_CODE[wrap[0]],
        _WRAP_CODE[wrap[1]],
        filter == "nearest",
        out,
    )
    if coverage.nearest is not None:
        out = out[coverage.nearest[0], coverage.nearest[1]]
    return out
