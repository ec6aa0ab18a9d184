"""The cross-fade of two warped textures (thesis eq. 3.13), for the pre-blended fallback keys.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, parallel=True)
def _cross_fade(a, b, w, out):
    h = a.shape[0]
    for y in numba.prange(h):
        for x in range(a.shape[1]):
            for c in range(a.shape[2]):
                out[y, x, c] = (1.0 - w) * a[y, x, c] + w * b[y, x, c]


def cross_fade(a: np.ndarray, b: np.ndarray, weight: float, out: np.ndarray | None = None) -> np.ndarray:
    """(1 - w) a + w b of two warped textures (h, w, c) float32 (thesis eq. 3.13), in parallel,
    into ``out`` when given (the fallback's pre-blended keys reuse one buffer)."""
    if out is None:
        out = np.empty_like(a)
    _cross_fade(np.ascontiguousarray(a), np.ascontiguousarray(b), float(weight), out)
    return out

