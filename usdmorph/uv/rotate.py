"""The shared ("interpolation") UV map, by the thesis's method (numpy only).

``rotate`` (thesis section 3.1, eq. 3.1-3.9, with the corrections in shared/method.md):
estimate one global angle between the two maps from signed corner angles, rotate the source
map by it about (0.5, 0.5), then blend the two maps linearly at ``blend``.
"""

from __future__ import annotations

import numpy as np

from ..model import SharedUV, Triangulation, UVSet
from ..triangles import count_orientation

UV_METHODS = ("rotate",)


def estimate_rotation(src_tri: np.ndarray, tgt_tri: np.ndarray) -> float:
    """The angle (radians) that best rotates the source triangles onto the target's.

    Per corner j of triangle i the signed angle between G_i->S_ij and H_i->T_ij (eq. 3.2, with
    atan2 instead of the thesis's arccos, which loses the sign), averaged on the circle
    (eq. 3.3-3.4): theta = arg sum(conj(a_ij) * b_ij).  Weighting each corner's unit vector by
    |a_ij| |b_ij| makes this exactly the least-squares (Procrustes) rotation about the
    centroids, and lets corners of degenerate triangles carry no weight.
    """
    a = src_tri - src_tri.mean(axis=1, keepdims=True)  # G_i -> S_ij   (eq. 3.1)
    b = tgt_tri - tgt_tri.mean(axis=1, keepdims=True)  # H_i -> T_ij
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    if not np.any(cross) and not np.any(dot):
        return 0.0
    return float(np.arctan2(cross.sum(), dot.sum()))


def rotate_about_centre(st: np.ndarray, angle: float, centre=(0.5, 0.5)) -> np.ndarray:
    """Rotate (..., 2) st counter-clockwise by ``angle`` radians about ``centre`` (eq. 3.5)."""
    c, s = np.cos(angle), np.sin(angle)
    d = st - np.asarray(centre)
    out = np.empty_like(d)
    out[..., 0] = c * d[..., 0] - s * d[..., 1]
    out[..., 1] = s * d[..., 0] + c * d[..., 1]
    return out + np.asarray(centre)


def fit_unit_square(values: np.ndarray, margin: float) -> tuple[np.ndarray, float, tuple[float, float]]:
    """Uniformly scale and move ``values`` into [margin, 1 - margin]² if they leave [0, 1]².

    Aspect ratio is kept (texture density stays isotropic). Returns (values, scale, offset).
    """
    lo, hi = values.min(axis=0), values.max(axis=0)
    if lo.min() >= 0.0 and hi.max() <= 1.0:
        return values, 1.0, (0.0, 0.0)
    span = float(max(hi - lo))
    scale = (1.0 - 2.0 * margin) / span if span > 0 else 1.0
    centre_in = (lo + hi) / 2.0
    offset = 0.5 - centre_in * scale
    return values * scale + offset, scale, (float(offset[0]), float(offset[1]))


def shared_corner_index(source: UVSet, target: UVSet) -> tuple[np.ndarray, np.ndarray, str]:
    """Connectivity of the shared map: two corners share a value only where they share one in
    both input maps. Returns (pairs (k, 2) of (source value, target value), corner_index (c,),
    interpolation)."""
    span = int(target.corner_index.max(initial=0)) + 1
    key = source.corner_index.astype(np.int64) * span + target.corner_index
    uniq_key, inverse = np.unique(key, return_inverse=True)  # sorted like the (source, target) pairs
    uniq = np.stack([uniq_key // span, uniq_key % span], axis=1)
    interpolation = "vertex" if source.interpolation == target.interpolation == "vertex" else "faceVarying"
    return uniq, inverse.reshape(-1).astype(np.int64), interpolation


def build_shared_uv(
    source: UVSet,
    target: UVSet,
    tris: Triangulation,
    blend: float = 0.5,
    method: str = "rotate",
    margin: float = 0.005,
) -> SharedUV:
    """Build the shared UV map of ``source`` and ``target`` (thesis section 3.1).

    Because U_ij = (1 - t) S'_ij + t T_ij for every triangle (shared/method.md, step 5-6), the
    per-triangle centroid moves and the corner averaging reduce exactly to rotating the
    source map and interpolating the two maps per UV value.
    """
    if method not in UV_METHODS:
        raise ValueError(f"unknown uv method {method!r}; choose from {', '.join(UV_METHODS)}")
    src_tri = source.corners()[tris.corners]
    tgt_tri = target.corners()[tris.corners]
    theta = estimate_rotation(src_tri, tgt_tri)

    pairs, corner_index, interpolation = shared_corner_index(source, target)
    s_rot = rotate_about_centre(source.values[pairs[:, 0]], theta)
    values = (1.0 - blend) * s_rot + blend * target.values[pairs[:, 1]]  # eq. 3.9
    if interpolation == "vertex":
        # keep a vertex primvar: one value per point, in point order
        order = pairs[:, 0]
        full = np.zeros((len(source.values), 2))
        full[order] = values
        unused = np.setdiff1d(np.arange(len(full)), order)
        if len(unused):  # points no face uses: rotate and blend them the same way
            full[unused] = (1.0 - blend) * rotate_about_centre(source.values[unused], theta) + blend * target.values[unused]
        values, corner_index = full, order[corner_index]
    values, scale, offset = fit_unit_square(values, margin)
    flipped, degenerate = count_orientation(values[corner_index][tris.corners], corner_index[tris.corners])
    deg = float(np.degrees(theta))
    return SharedUV(
        values=values,
        corner_index=corner_index,
        interpolation=interpolation,
        method=method,
        blend=float(blend),
        rotation_degrees=deg,
        flipped=flipped,
        degenerate=degenerate,
        fit_scale=float(scale),
        fit_offset=offset,
    )

