"""The cross-fade of two warped textures (thesis eq. 3.13), for the pre-blended fallback keys.
"""

from __future__ import annotations

import numpy as np

from .._kernels import pixels as _k


def cross_fade(a: np.ndarray, b: np.ndarray, weight: float, out: np.ndarray | None = None) -> np.ndarray:
    """(1 - w) a + w b of two warped textures (h, w, c) float32 (thesis eq. 3.13), in parallel,
    into ``out`` when given (the fallback's pre-blended keys reuse one buffer)."""
    if out is None:
        out = np.empty_like(a)
    _k.cross_fade(np.ascontiguousarray(a), np.ascontiguousarray(b), float(weight), out)
    return out
