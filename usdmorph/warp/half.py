"""float32 -> IEEE 754 half precision, in a compiled parallel kernel: the planes of every EXR
written (numpy's ``astype(np.float16)`` converts about 110M values a second on one core; a 4096²
RGB texture is 50M). Round to nearest, ties to even, the same bits as numpy's conversion for
every finite value and infinity (tested); any NaN becomes a quiet NaN of its sign.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, inline="always")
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


@numba.njit(cache=True, nogil=True, inline="always")
def _half_bits_clamped(bits):
    """``_half_bits`` of the value clamped to half's range first (beyond +-65504, infinities
    included, the largest finite half; NaN stays NaN): as ``np.clip(v, -65504, 65504)`` then
    converted, without the pass over the pixels that clipping costs."""
    mag = bits & np.uint32(0x7FFFFFFF)
    if mag > np.uint32(0x477FE000) and mag <= np.uint32(0x7F800000):  # beyond 65504, up to infinity
        return np.uint16((bits >> np.uint32(16)) & np.uint32(0x8000)) | np.uint16(0x7BFF)
    return _half_bits(bits)


@numba.njit(cache=True, nogil=True, parallel=True)
def _to_half(bits, out, clamp):
    h, w, c = bits.shape
    for y in numba.prange(h):
        for x in range(w):
            for k in range(c):
                out[k, y, x] = _half_bits_clamped(bits[y, x, k]) if clamp else _half_bits(bits[y, x, k])


@numba.njit(cache=True, nogil=True, parallel=True)
def _blend_to_half(a, b, weight, out):
    h, w, c = a.shape
    for y in numba.prange(h):
        row = np.empty((w, c), dtype=np.float32)
        for x in range(w):
            for k in range(c):  # warp.blend.cross_fade's arithmetic, to the same float32
                row[x, k] = (1.0 - weight) * a[y, x, k] + weight * b[y, x, k]
        bits = row.view(np.uint32)
        for x in range(w):
            for k in range(c):
                out[k, y, x] = _half_bits_clamped(bits[x, k])


def to_half_planes(pixels: np.ndarray, clamp: bool = False) -> np.ndarray:
    """(c, h, w) float16: the channels of (h, w, c) float32 ``pixels`` as contiguous planes,
    in one pass over them; ``clamp``: values beyond half's range become +-65504 (an EXR's
    pixels), else infinity as numpy's conversion."""
    src = np.ascontiguousarray(pixels, dtype=np.float32)
    out = np.empty((src.shape[2], *src.shape[:2]), dtype=np.uint16)
    _to_half(src.view(np.uint32), out, bool(clamp))
    return out.view(np.float16)


def blend_to_half_planes(a: np.ndarray, b: np.ndarray, weight: float) -> np.ndarray:
    """``to_half_planes(cross_fade(a, b, weight), clamp=True)`` in one pass, without the
    float32 image between (a fallback key's pixels go straight to its EXR)."""
    a32, b32 = (np.ascontiguousarray(x, dtype=np.float32) for x in (a, b))
    out = np.empty((a32.shape[2], *a32.shape[:2]), dtype=np.uint16)
    _blend_to_half(a32, b32, float(weight), out)
    return out.view(np.float16)
