"""Texture lookups through the shared map (thesis eq. 3.10-3.11): the separable reconstruction
filters (nearest, bilinear, Catmull-Rom bicubic, lanczos3) under the four wrap modes, the
per-texel sampler with its footprint supersampling, and the per-triangle Jacobians that size the
footprint (``src/sampling.cpp``; ``warp/resample.py`` is the face)."""

from __future__ import annotations

from ..tolerances import LANCZOS_CENTRE, SINGULAR_JACOBIAN
from . import _c, _native, thread_count


def sample(tri_id, inside, bary, src_tri_st, jac, subs, texture, wrap_s, wrap_t, kind, radius, out, lo=0.0):
    """Per output texel of ``tri_id`` (h, w) int32 (-1: none): the same barycentric point
    (``bary`` (h, w, 3) float32) of the input triangle ``src_tri_st`` (t, 3, 2) float64, looked
    up in ``texture`` (th, tw, ch) float32 with filter ``kind`` (0 nearest, 1 bilinear, 2
    bicubic, 3 lanczos3; support ``radius``) and wrap modes ``wrap_s``/``wrap_t`` (0 repeat, 1
    clamp, 2 mirror, 3 black), into ``out`` (h, w, ch) float32; where ``subs[k]`` (t,) int32 > 1
    the mean of subs x subs sub-samples over the texel's footprint through ``jac`` (t, 2, 2)
    (input texels per output texel). Sharp filters are clamped at ``lo``. Along a row inside one
    triangle (``inside`` (h, w) bool) the point is stepped by the Jacobian's first column."""
    _native.sample(thread_count(), _c(tri_id), _c(inside), _c(bary), _c(src_tri_st), _c(jac), _c(subs), _c(texture), wrap_s,
                   wrap_t, kind, radius, out,
                   float(lo), LANCZOS_CENTRE)


def jacobians(shared_tri_st, input_tri_st, out_w, out_h, in_w, in_h, limit, slack, jac, subs):
    """Per triangle, d in_px / d out_px into ``jac`` (t, 2, 2) float64 (zero where the shared
    triangle is flat) and the sub-samples per axis into ``subs`` (t,) int32: its larger singular
    value less ``slack``, rounded up, in [1, ``limit``]."""
    _native.jacobians(thread_count(), _c(shared_tri_st), _c(input_tri_st), out_w, out_h, in_w, in_h, limit, slack, jac, subs,
                      SINGULAR_JACOBIAN)
