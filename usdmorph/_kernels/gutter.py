"""The gutter's nearest-known-texel search and the gather that fills it (``src/gutter.cpp``;
``warp/gutter.py`` is the face)."""

from __future__ import annotations

import numpy as np

from . import _c, _native, thread_count


def nearest_known(known):
    """(h, w, 2) int32 offsets (dy, dx) from every texel of ``known`` (h, w) bool to a nearest
    known texel: the exact Euclidean feature transform of Felzenszwalb and Huttenlocher (2012),
    both passes in parallel; ties go to the lower row, then the lower column."""
    off = np.empty((*known.shape, 2), np.int32)
    _native.nearest_known(thread_count(), _c(known), off)
    return off


def dilate(img, off):
    """Each texel of ``img`` (h, w, ch) float32 whose offset in ``off`` is not (0, 0) takes the
    value of the texel there, in place."""
    _native.dilate(thread_count(), img, _c(off))
