"""Per-texel passes over (h, w, c) float32 images: the cross-fade (thesis eq. 3.13), float32 ->
IEEE 754 half bits (round to nearest, ties to even: numpy's bits for every finite value and
infinity), and unit normals re-expressed in the shared map's tangent frames."""

from __future__ import annotations

import numpy as np

from ._jit import inline, parallel, prange
from .geometry import unit_or_z


@parallel
def cross_fade(a, b, w, out):
    """out = (1 - w) a + w b."""
    h = a.shape[0]
    for y in prange(h):
        for x in range(a.shape[1]):
            for c in range(a.shape[2]):
                out[y, x, c] = (1.0 - w) * a[y, x, c] + w * b[y, x, c]


@inline
def _half_bits(bits):
    """The half's bits for a float32's bits (uint32)."""
    sign = np.uint16((bits >> np.uint32(16)) & np.uint32(0x8000))
    mag = bits & np.uint32(0x7FFFFFFF)
    if mag > np.uint32(0x7F800000):  # NaN
        return sign | np.uint16(0x7E00)
    if mag >= np.uint32(0x477FF000):  # 65520 and beyond round to infinity
        return sign | np.uint16(0x7C00)
    if mag < np.uint32(0x38800000):  # below 2^-14: a subnormal half, in units of 2^-24
        exponent = np.int64(mag >> np.uint32(23))
        if exponent < 102:  # below 2^-25 (and 2^-25 itself, a tie, to even): zero
            return sign
        mantissa = np.int64(mag & np.uint32(0x7FFFFF)) | np.int64(0x800000)
        shift = 126 - exponent  # 14..24: value * 2^24 = mantissa / 2^shift
        q = mantissa >> shift
        r = mantissa & ((np.int64(1) << shift) - 1)
        half = np.int64(1) << (shift - 1)
        if r > half or (r == half and (q & 1)):
            q += 1  # 1024 is the least normal half: its bits, as it should
        return sign | np.uint16(q)
    base = (mag >> np.uint32(13)) - np.uint32(0x1C000)  # rebias the exponent 127 -> 15
    rest = mag & np.uint32(0x1FFF)
    if rest > np.uint32(0x1000) or (rest == np.uint32(0x1000) and (base & np.uint32(1))):
        base += np.uint32(1)  # a carry out of the mantissa moves up the exponent, as it should
    return sign | np.uint16(base)


@inline
def _half_bits_clamped(bits):
    """``_half_bits`` of the value clamped to half's range first (beyond +-65504, infinities
    included, the largest finite half; NaN stays NaN): as ``np.clip(v, -65504, 65504)`` then
    converted, without the pass over the pixels that clipping costs."""
    mag = bits & np.uint32(0x7FFFFFFF)
    if mag > np.uint32(0x477FE000) and mag <= np.uint32(0x7F800000):  # beyond 65504, up to infinity
        return np.uint16((bits >> np.uint32(16)) & np.uint32(0x8000)) | np.uint16(0x7BFF)
    return _half_bits(bits)


@parallel
def to_half(bits, out, clamp):
    """out (c, h, w) uint16: the half bits of ``bits`` (h, w, c) uint32 (a float32 image's),
    clamped to half's range when ``clamp``."""
    h, w, c = bits.shape
    for y in prange(h):
        for x in range(w):
            for k in range(c):
                out[k, y, x] = _half_bits_clamped(bits[y, x, k]) if clamp else _half_bits(bits[y, x, k])


@parallel
def blend_to_half(a, b, weight, out):
    """out (c, h, w) uint16: the clamped half bits of ``cross_fade(a, b, weight)``, row by row."""
    h, w, c = a.shape
    for y in prange(h):
        row = np.empty((w, c), dtype=np.float32)
        for x in range(w):
            for k in range(c):  # cross_fade's arithmetic, to the same float32
                row[x, k] = (1.0 - weight) * a[y, x, k] + weight * b[y, x, k]
        bits = row.view(np.uint32)
        for x in range(w):
            for k in range(c):
                out[k, y, x] = _half_bits_clamped(bits[x, k])


@parallel
def reframe(img, tri_id, offsets, has_offsets, u):
    """Each texel's normal (x, y) turned by its triangle's ``u`` (t, 2, 2) (a gutter texel's:
    its nearest covered texel's, through ``offsets`` (h, w, 2) when ``has_offsets``), made unit."""
    h, w = tri_id.shape
    for y in prange(h):
        for x in range(w):
            k = tri_id[y, x]
            if k < 0 and has_offsets:
                k = tri_id[y + offsets[y, x, 0], x + offsets[y, x, 1]]
            nx, ny, nz = img[y, x, 0], img[y, x, 1], img[y, x, 2]
            if k >= 0:
                nx, ny = u[k, 0, 0] * nx + u[k, 0, 1] * ny, u[k, 1, 0] * nx + u[k, 1, 1] * ny
            img[y, x, 0], img[y, x, 1], img[y, x, 2] = unit_or_z(nx, ny, nz)


@parallel
def normalise(img):
    """Each texel's (x, y, z) made unit, (0, 0, 1) where it has no length."""
    for y in prange(img.shape[0]):
        for x in range(img.shape[1]):
            img[y, x, 0], img[y, x, 1], img[y, x, 2] = unit_or_z(img[y, x, 0], img[y, x, 1], img[y, x, 2])
