"""Re-sampling a texture through the shared UV map (inverse mapping, thesis eq. 3.10-3.11).

For every texel of the output image: the shared-map triangle K that covers it and the
barycentric coordinates there (``raster.rasterize``), the same barycentric point of the
input-map triangle J, and a filtered lookup of the input texture at that point (lanczos3,
Catmull-Rom bicubic, bilinear or the thesis's nearest copy; supersampled over the texel's
footprint where the map shrinks the texture). Texels within two texels of a triangle take its
border's colour (``raster`` ring), or, near a seam, the surface across it (``seams``); the
rest of the gutter takes the colour of the nearest texel that has one (``gutter``).
"""

from __future__ import annotations

import numpy as np

from .._kernels import sampling as _k
from ..options import FILTERS
from .coverage import Coverage
from .gutter import dilate, nearest_known

#: the separable reconstruction kernels: code, support radius in texels
_KERNEL = {"nearest": (0, 0), "bilinear": (1, 1), "bicubic": (2, 2), "lanczos3": (3, 3)}


#: at most this many sub-samples per axis where the shared map shrinks the texture
MAX_SUPERSAMPLES = 8


#: stretches up to this much past a whole number of texels round down (see ``supersamples``)
SUPERSAMPLE_SLACK = 0.25


WRAP_MODES = ("repeat", "clamp", "mirror", "black")


_WRAP_CODE = {m: i for i, m in enumerate(WRAP_MODES)}


def pixel_jacobians(shared_tri_st: np.ndarray, input_tri_st: np.ndarray, out_size: tuple[int, int],
                    in_size: tuple[int, int], limit: int = MAX_SUPERSAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle: (t, 2, 2) input-texture pixels per output pixel (d in_px / d out_px; zero
    for triangles of no area in the shared map), and (t,) int32 sub-samples per axis: the
    Jacobian's larger singular value (input texels one output texel spans) rounded up after
    ``SUPERSAMPLE_SLACK`` (a map at equal resolution rounds to 1.0001, and 2 x 2 sub-samples
    there would only blur), 1 where it does not shrink, at most ``limit``."""
    n = len(shared_tri_st)
    jac = np.empty((n, 2, 2))
    subs = np.empty(n, dtype=np.int32)
    _k.jacobians(np.ascontiguousarray(shared_tri_st, dtype=np.float64), np.ascontiguousarray(input_tri_st, dtype=np.float64),
               float(out_size[0]), float(out_size[1]), float(in_size[0]), float(in_size[1]), int(limit),
               SUPERSAMPLE_SLACK, jac, subs)
    return jac, subs


def warp_texture(
    texture: np.ndarray,
    coverage: Coverage,
    input_tri_st: np.ndarray,
    wrap: tuple[str, str] = ("repeat", "repeat"),
    filter: str = "bilinear",
    supersample: bool = True,
    signed: bool = False,
    at_texels: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Re-sample ``texture`` from its own UV map into the shared map.

    texture : (th, tw, ch) float32 scene-linear, rows from the top.
    input_tri_st : (t, 3, 2) float64, the triangles in the texture's own map, in the same
    order as the shared-map triangles ``coverage`` was computed from.
    ``filter``: lanczos3, bicubic (Catmull-Rom), bilinear or nearest reconstruction; where the
    shared map shrinks the texture, each texel averages n x n filtered sub-samples spread over
    its footprint (``supersample``; n follows the triangle's Jacobian, at most 8). The sharp
    filters' negative lobes are clamped at 0 (no negative light) unless the values are
    ``signed`` (normals, displacement). ``at_texels``: (flat texel indices (k,), st (k, 2)),
    texels whose point in the texture is given one by one instead (a surface correspondence's
    seams, ``warp/transfer.py``), looked up with the filter and no footprint.
    Returns (h, w, ch) float32 with every texel defined (gutter filled).
    """
    if filter not in FILTERS:
        raise ValueError(f"unknown filter {filter!r}; choose from {', '.join(FILTERS)}")
    h, w = coverage.shape
    tex = np.ascontiguousarray(texture, dtype=np.float32)
    src = np.ascontiguousarray(input_tri_st, dtype=np.float64)
    supersample = supersample and filter != "nearest"  # the thesis's copy stays a plain copy
    if coverage.tri_st is not None and supersample:
        jac, subs = pixel_jacobians(coverage.tri_st, src, (w, h), (tex.shape[1], tex.shape[0]))
    else:
        jac = np.zeros((len(src), 2, 2))
        subs = np.ones(len(src), dtype=np.int32)
    kind, radius = _KERNEL[filter]
    offsets = coverage.gutter_offsets
    if offsets is None:  # every texel has a triangle, or none has
        hit = coverage.tri_id >= 0
        if not hit.any():  # nothing to sample or fill from
            return np.zeros((h, w, tex.shape[2]), dtype=np.float32)
        if not hit.all():  # a Coverage made without its offsets
            offsets = nearest_known(hit)
    out = np.empty((h, w, tex.shape[2]), dtype=np.float32)  # every texel is sampled or filled
    _k.sample(coverage.tri_id, coverage.inside, coverage.bary, src, jac, subs, tex, _WRAP_CODE[wrap[0]],
            _WRAP_CODE[wrap[1]], kind, radius, out, -np.inf if signed else 0.0)
    if at_texels is not None and len(at_texels[0]):
        texels, st = at_texels
        out.reshape(-1, tex.shape[2])[texels] = sample_at(tex, st, wrap, filter, signed)
    if offsets is not None:
        dilate(out, offsets)
    return out


def sample_at(texture: np.ndarray, st: np.ndarray, wrap: tuple[str, str] = ("repeat", "repeat"),
              filter: str = "bilinear", signed: bool = False) -> np.ndarray:
    """(k, ch) float32: ``texture`` looked up with the filter at each of ``st`` (k, 2), one
    sample each (each point a triangle of three equal corners through the warp's kernel)."""
    k = len(st)
    tex = np.ascontiguousarray(texture, dtype=np.float32)
    out = np.empty((1, k, tex.shape[2]), dtype=np.float32)
    if k == 0:
        return out[0]
    corners = np.repeat(np.asarray(st, dtype=np.float64)[:, None, :], 3, axis=1)
    bary = np.zeros((1, k, 3), dtype=np.float32)
    bary[..., 0] = 1.0
    kind, radius = _KERNEL[filter]
    _k.sample(np.arange(k, dtype=np.int32)[None, :], np.zeros((1, k), dtype=np.bool_), bary,
            np.ascontiguousarray(corners), np.zeros((k, 2, 2)),
            np.ones(k, dtype=np.int32), tex, _WRAP_CODE[wrap[0]], _WRAP_CODE[wrap[1]], kind, radius, out,
            -np.inf if signed else 0.0)
    return out[0]

