"""Per-texel passes over (h, w, c) float32 images: the cross-fade (thesis eq. 3.13), float32 ->
IEEE 754 half bits (round to nearest, ties to even: numpy's bits for every finite value and
infinity), and unit normals re-expressed in the shared map's tangent frames (``src/pixels.cpp``)."""

from __future__ import annotations

from ..tolerances import ZERO_LENGTH
from . import _c, _native, thread_count


def cross_fade(a, b, w, out):
    """out = (1 - w) a + w b, all (h, w, c) float32."""
    _native.cross_fade(thread_count(), _c(a), _c(b), float(w), out)


def to_half(bits, out, clamp):
    """out (c, h, w) uint16: the half bits of ``bits`` (h, w, c) uint32 (a float32 image's),
    clamped to half's range (+-65504; NaN stays NaN) when ``clamp``."""
    _native.to_half(thread_count(), _c(bits), out, bool(clamp))


def blend_to_half(a, b, weight, out):
    """out (c, h, w) uint16: the clamped half bits of ``cross_fade(a, b, weight)``."""
    _native.blend_to_half(thread_count(), _c(a), _c(b), float(weight), out)


def reframe(img, tri_id, offsets, has_offsets, u):
    """Each texel's normal (x, y) in ``img`` (h, w, 3) float32 turned by its triangle's ``u``
    (t, 2, 2) (a gutter texel's: its nearest covered texel's, through ``offsets`` (h, w, 2)
    int32 when ``has_offsets``), made unit ((0, 0, 1) where it has no length), in place."""
    _native.reframe(thread_count(), img, _c(tri_id), _c(offsets), bool(has_offsets), _c(u), ZERO_LENGTH)


def normalise(img):
    """Each texel's (x, y, z) of ``img`` (h, w, 3) float32 made unit, (0, 0, 1) where it has no
    length, in place."""
    _native.normalise(thread_count(), img, ZERO_LENGTH)
