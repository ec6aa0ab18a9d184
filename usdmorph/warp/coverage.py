"""Where each texel of the output lands in the shared map: rasterised once per morph and
used for every texture (``Coverage``), with the seam-aware gutter (``warp/seams.py``) and the
dilation offsets of the rest of the gutter (``gutter.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..raster import rasterize, uv_to_pixel
from .gutter import nearest_known
from .seams import Seams, continue_across


@dataclass(frozen=True)
class Coverage:
    """Where each output texel lands in the shared map (computed once, used for every texture).

    tri_id (h, w) int32, -1 for gutter; bary (h, w, 3) float32; inside (h, w) bool;
    tri_st (t, 3, 2) float64, the shared-map triangles (for the per-triangle Jacobians).
    """

    tri_id: np.ndarray
    bary: np.ndarray
    inside: np.ndarray
    tri_st: np.ndarray | None = None  # (t, 3, 2) the shared-map triangles it was made from
    gutter_offsets: np.ndarray | None = None  # (h, w, 2) int32 to a nearest texel with a triangle

    @property
    def shape(self) -> tuple[int, int]:
        return self.tri_id.shape  # type: ignore[return-value]

    @property
    def covered_fraction(self) -> float:
        return float(self.inside.mean())


def compute_coverage(shared_tri_st: np.ndarray, size: tuple[int, int], ring: float = 2.0,
                     seams: Seams | None = None, reach: float = 0.0) -> Coverage:
    """Rasterise the shared map once. ``size`` is (width, height). With ``seams``, gutter
    texels within ``reach`` texels of a seam show the surface across it (``warp/seams.py``)."""
    width, height = size
    tri_id, bary, inside = rasterize(shared_tri_st, width, height, ring=ring)
    if seams is not None and reach > 0:
        tri_px = uv_to_pixel(np.asarray(shared_tri_st, dtype=np.float64).reshape(-1, 2), width, height)
        continue_across(tri_px.reshape(-1, 3, 2), seams, inside, tri_id, bary, reach)
    hit = tri_id >= 0
    # the gutter's dilation depends only on where triangles are: found once for every texture
    offsets = nearest_known(hit) if hit.any() and not hit.all() else None
    return Coverage(tri_id=tri_id, bary=bary, inside=inside,
                    tri_st=np.ascontiguousarray(shared_tri_st, dtype=np.float64), gutter_offsets=offsets)

