"""The gutter beyond the seam-aware ring: every texel no triangle covers takes the value of
the nearest texel that has one (a two-pass exact nearest search, then a gather).
"""

from __future__ import annotations

import numpy as np

from .._kernels import gutter as _k
from ..channels import TRANSPARENT, has_alpha


def nearest_known(known: np.ndarray) -> np.ndarray:
    """(h, w, 2) int32 offsets (dy, dx) from every texel of ``known`` (h, w) bool to a nearest
    known texel, (0, 0) on the known ones: the exact Euclidean feature transform of Felzenszwalb
    and Huttenlocher (2012), separable, both passes in parallel; ties go to the lower row, then
    the lower column, whatever the thread count. Needs at least one known texel."""
    return _k.nearest_known(np.ascontiguousarray(known, dtype=np.bool_))


def dilate(img: np.ndarray, offsets: np.ndarray) -> None:
    """Fill ``img`` (h, w, ch) float32 in place through ``nearest_known``'s ``offsets``."""
    _k.dilate(img, offsets)


def dilate_gutter(img: np.ndarray, known: np.ndarray) -> None:
    """Fill every texel of ``img`` (h, w, ch) where ``known`` is False, in place, with the colour
    of a nearest known texel: each island's colours run out to halfway to the next island, so
    MIP levels averaging an island's border see that island, not its neighbours."""
    dilate(img, nearest_known(known))


def unpremultiply(pixels: np.ndarray, layout: str) -> np.ndarray:
    """(h, w, c) premultiplied -> straight, alpha clamped to [0, 1] (sharp filters overshoot).
    Fully transparent texels have no colour of their own: they take the straight colour of the
    nearest texel that has some alpha, so a renderer's own filtering at a cut-out's edge does
    not pull in black."""
    if not has_alpha(layout):
        return pixels
    alpha = np.clip(pixels[..., -1:], 0.0, 1.0)
    seen = alpha[..., 0] > TRANSPARENT
    colour = np.where(seen[..., None], pixels[..., :-1] / np.maximum(alpha, TRANSPARENT), 0.0).astype(np.float32)
    if seen.any() and not seen.all():
        dilate_gutter(colour, seen)
    return np.ascontiguousarray(np.concatenate([colour, alpha], axis=2), dtype=np.float32)
