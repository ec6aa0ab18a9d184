"""float32 -> IEEE 754 half precision, in a compiled parallel kernel (``_kernels/pixels.py``):
the planes of every EXR written (numpy's ``astype(np.float16)`` converts about 110M values a second on one core; a 4096²
RGB texture is 50M). Round to nearest, ties to even, the same bits as numpy's conversion for
every finite value and infinity (tested); any NaN becomes a quiet NaN of its sign.
"""

from __future__ import annotations

import numpy as np

from .._kernels import pixels as _k


def to_half_planes(pixels: np.ndarray, clamp: bool = False) -> np.ndarray:
    """(c, h, w) float16: the channels of (h, w, c) float32 ``pixels`` as contiguous planes,
    in one pass over them; ``clamp``: values beyond half's range become +-65504 (an EXR's
    pixels), else infinity as numpy's conversion."""
    src = np.ascontiguousarray(pixels, dtype=np.float32)
    out = np.empty((src.shape[2], *src.shape[:2]), dtype=np.uint16)
    _k.to_half(src.view(np.uint32), out, bool(clamp))
    return out.view(np.float16)


def blend_to_half_planes(a: np.ndarray, b: np.ndarray, weight: float) -> np.ndarray:
    """``to_half_planes(cross_fade(a, b, weight), clamp=True)`` in one pass, without the
    float32 image between (a fallback key's pixels go straight to its EXR)."""
    a32, b32 = (np.ascontiguousarray(x, dtype=np.float32) for x in (a, b))
    out = np.empty((a32.shape[2], *a32.shape[:2]), dtype=np.uint16)
    _k.blend_to_half(a32, b32, float(weight), out)
    return out.view(np.float16)
