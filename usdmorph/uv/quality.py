"""How good a shared UV map is, measured against both input maps (numpy, numba).

Per triangle, the affine map from an input map's triangle to the shared map's has singular
values s1 >= s2. Angle distortion is s1 / s2 (1 for a similarity); area distortion is
s1 s2 divided by the whole map's area ratio, folded so that shrinking and growing count alike
(max(r, 1 / r), 1 when the triangle keeps its share of the map). Statistics weight triangles by
their 3D area and skip those degenerate in either map. Texel density retained is, per chart,
the square root of (shared-map texels per unit of surface) / (input texels per unit of
surface), with each map's own texture size. Overlap is the share of covered texel centres of
the output texture that more than one triangle covers.
"""

from __future__ import annotations

import numpy as np

from ..raster import coverage_count
from ..tolerances import TINY
from ..triangles import degenerate_mask, edge_matrix, inverse_2x2, signed_areas, singular_values_2x2


def _weighted_quantile(x: np.ndarray, w: np.ndarray, q: float) -> float:
    if len(x) == 0:
        return float("nan")
    order = np.argsort(x)
    cw = np.cumsum(w[order])
    if cw[-1] <= 0:
        return float(np.quantile(x, q))
    return float(x[order][min(np.searchsorted(cw, q * cw[-1]), len(x) - 1)])


def _stats(x: np.ndarray, w: np.ndarray) -> dict:
    if len(x) == 0:
        return {"mean": None, "p95": None, "max": None}
    wsum = w.sum()
    mean = float((x * w).sum() / wsum) if wsum > 0 else float(x.mean())
    return {"mean": round(mean, 6), "p95": round(_weighted_quantile(x, w, 0.95), 6), "max": round(float(x.max()), 6)}


def distortion(shared_tri: np.ndarray, input_tri: np.ndarray, weight: np.ndarray) -> dict:
    """Angle and area distortion of the shared map against one input map (module docstring)."""
    ok = ~degenerate_mask(shared_tri) & ~degenerate_mask(input_tri)
    m = edge_matrix(shared_tri[ok]) @ inverse_2x2(edge_matrix(input_tri[ok]))[0]  # input -> shared
    sv = singular_values_2x2(m)
    s1, s2 = sv[:, 0], np.maximum(sv[:, 1], TINY)
    w = weight[ok]
    det = np.abs(signed_areas(shared_tri[ok])) / np.abs(signed_areas(input_tri[ok]))
    global_ratio = np.abs(signed_areas(shared_tri[ok])).sum() / max(np.abs(signed_areas(input_tri[ok])).sum(), TINY)
    r = det / global_ratio
    return {
        "angle": _stats(s1 / s2, w),
        "area": _stats(np.maximum(r, 1.0 / r), w),
        "triangles_measured": int(ok.sum()),
    }


def density_retained(shared_tri: np.ndarray, input_tri: np.ndarray, labels: np.ndarray, count: int,
                     area3d: np.ndarray, shared_size: int, input_size: tuple[int, int]) -> dict:
    """Per chart sqrt(shared texel density / input texel density), 3D-area weighted mean and
    5th percentile (the worst-served 5 % of the surface)."""
    sh = np.bincount(labels, weights=np.abs(signed_areas(shared_tri)), minlength=count) * shared_size * shared_size
    inp = np.bincount(labels, weights=np.abs(signed_areas(input_tri)), minlength=count) * input_size[0] * input_size[1]
    surf = np.bincount(labels, weights=area3d, minlength=count)
    ok = (sh > 0) & (inp > 0) & (surf > 0)
    ratio = np.sqrt(sh[ok] / inp[ok])
    if not np.any(ok):
        return {"mean": None, "p5": None}
    return {"mean": round(float((ratio * surf[ok]).sum() / surf[ok].sum()), 4),
            "p5": round(_weighted_quantile(ratio, surf[ok], 0.05), 4)}


def overlap(tri_st: np.ndarray, size: tuple[int, int]) -> float:
    """Share of the covered texel centres of a ``size`` (w, h) grid over [0, 1]² that two or
    more triangles cover."""
    count = coverage_count(tri_st, size[0], size[1])
    covered = int((count > 0).sum())
    return float((count > 1).sum()) / covered if covered else 0.0
