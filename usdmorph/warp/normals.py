"""Tangent-space normal maps through the shared map: each warped normal re-expressed in the
shared map's tangent frame, and blends of unit vectors made unit again.

A renderer rebuilds a shading normal from a tangent-space normal map with per-triangle frames
of the geometry it draws and the UV map it reads (T = dP/ds, B = dP/dt, Gram-Schmidt against the
face normal N: T' = normalize(T - (T.N) N), B' = +-N x T'). Each end of the morph is re-expressed
exactly so: the source's normals with the source's frames and the shared map's on the source
geometry, the target's on the target's (``frame_turns``). Where the shared map is conformal to
the input on the surface this is the 2D turn of the st -> st map (``tangent_turns``); where it is
not (a UV layout on a squashed or twisted surface) only the 3D frames are right.
"""

from __future__ import annotations

import numpy as np

from .._kernels import pixels as _k
from ..tolerances import SINGULAR_ST_FRAME, ZERO_LENGTH
from ..triangles import edge_matrix, inverse_2x2
from .coverage import Coverage


def tangent_turns(shared_tri_st: np.ndarray, input_tri_st: np.ndarray) -> np.ndarray:
    """(t, 2, 2) per triangle: the orthogonal part (polar decomposition) of the map from the
    input's st to the shared st, a rotation or, where the shared map mirrors the triangle, a
    reflection. A tangent-space normal's (x, y) turns with it: the tangent frame follows
    d P / d st, so if st' = J st then (x', y') = U (x, y). Identity where a triangle is flat."""
    inv, ok = inverse_2x2(edge_matrix(np.asarray(input_tri_st, dtype=np.float64)), tol=SINGULAR_ST_FRAME)
    j = edge_matrix(np.asarray(shared_tri_st, dtype=np.float64)) @ inv
    det = j[:, 0, 0] * j[:, 1, 1] - j[:, 0, 1] * j[:, 1, 0]
    turn = np.arctan2(j[:, 1, 0] - j[:, 0, 1], j[:, 0, 0] + j[:, 1, 1])  # rotations: [[c, -s], [s, c]]
    flip = np.arctan2(j[:, 1, 0] + j[:, 0, 1], j[:, 0, 0] - j[:, 1, 1])  # reflections: [[c, s], [s, -c]]
    mirrored = det < 0
    a = np.where(mirrored, flip, turn)
    c, s = np.cos(a), np.sin(a)
    u = np.empty((len(j), 2, 2))
    u[:, 0, 0] = c
    u[:, 0, 1] = np.where(mirrored, s, -s)
    u[:, 1, 0] = s
    u[:, 1, 1] = np.where(mirrored, -c, c)
    u[~ok | (det == 0)] = np.eye(2)
    return u


def tangent_frames(tri_points: np.ndarray, tri_st: np.ndarray):
    """Per triangle the renderer's tangent frame of a UV map on a geometry: (T', B', N, ok),
    each (t, 3) float64. ``tri_points`` (t, 3, 3), ``tri_st`` (t, 3, 2) in the map's own space.
    T' and B' are dP/ds and dP/dt made orthonormal against the face normal N (Gram-Schmidt), B'
    keeping dP/dt's side (a mirrored map's frame is left-handed); ``ok`` is False where the
    triangle or its UVs are degenerate."""
    p = np.asarray(tri_points, dtype=np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    inv, ok = inverse_2x2(edge_matrix(np.asarray(tri_st, dtype=np.float64)), tol=SINGULAR_ST_FRAME)
    d = np.stack([e1, e2], axis=2) @ inv  # columns dP/ds, dP/dt
    n = np.cross(e1, e2)
    n_len = np.linalg.norm(n, axis=1)
    n = n / np.where(n_len > ZERO_LENGTH, n_len, 1.0)[:, None]
    t = d[:, :, 0] - np.einsum("ti,ti->t", d[:, :, 0], n)[:, None] * n
    t_len = np.linalg.norm(t, axis=1)
    t = t / np.where(t_len > ZERO_LENGTH, t_len, 1.0)[:, None]
    nt = np.cross(n, t)
    side = np.sign(np.einsum("ti,ti->t", nt, d[:, :, 1]))
    b = np.where(side < 0, -1.0, 1.0)[:, None] * nt
    return t, b, n, ok & (n_len > ZERO_LENGTH) & (t_len > ZERO_LENGTH)


def frame_turns(tri_points: np.ndarray, shared_tri_st: np.ndarray, input_tri_st: np.ndarray) -> np.ndarray:
    """(t, 2, 2) per triangle: what takes a tangent-space normal's (x, y) from the input map's
    frame to the shared map's, both on ``tri_points`` (``tangent_frames``): with w = x Ti' +
    y Bi' + z N, x' = w.Ts' and y' = w.Bs' (z' = z). Orthogonal: a turn, or a reflection where
    one map mirrors the other. Identity where either frame is degenerate."""
    return turns_between(tangent_frames(tri_points, input_tri_st), tangent_frames(tri_points, shared_tri_st))


def turns_between(frames_in, frames_out) -> np.ndarray:
    """(t, 2, 2): a tangent-space normal's (x, y) from frames ``frames_in`` to ``frames_out``
    (each ``tangent_frames``' (T', B', N, ok)); identity where either is degenerate."""
    ti, bi, _n, ok_i = frames_in
    ts, bs, _n, ok_s = frames_out
    u = np.empty((len(ti), 2, 2))
    u[:, 0, 0] = np.einsum("ti,ti->t", ti, ts)
    u[:, 0, 1] = np.einsum("ti,ti->t", bi, ts)
    u[:, 1, 0] = np.einsum("ti,ti->t", ti, bs)
    u[:, 1, 1] = np.einsum("ti,ti->t", bi, bs)
    u[~(ok_i & ok_s)] = np.eye(2)
    return u


def reframe_normals(normals: np.ndarray, coverage: Coverage, input_tri_st: np.ndarray,
                    tri_points: np.ndarray | None = None, shared_tri_st: np.ndarray | None = None) -> np.ndarray:
    """A warped tangent-space normal map (h, w, 3), values in [-1, 1], re-expressed in the shared
    map's tangent frames and renormalised, in place; a gutter texel takes its nearest covered
    texel's frame. With ``tri_points`` (the end's geometry, (t, 3, 3)) and ``shared_tri_st`` (the
    shared map in its own space) the frames are the renderer's 3D ones (``frame_turns``; exact);
    without, the 2D turn of the st -> st map (``tangent_turns``). Returns it."""
    if coverage.tri_st is None:
        raise ValueError("reframing normals needs the coverage's shared-map triangles")
    if tri_points is not None:
        u = frame_turns(tri_points, coverage.tri_st if shared_tri_st is None else shared_tri_st, input_tri_st)
    else:
        u = tangent_turns(coverage.tri_st, input_tri_st)
    offsets = coverage.gutter_offsets
    _k.reframe(normals, coverage.tri_id, offsets if offsets is not None else np.zeros((1, 1, 2), np.int32),
             offsets is not None, u)
    return normals


def normalise(img: np.ndarray) -> np.ndarray:
    """Unit vectors (h, w, 3), in place ((0, 0, 1) where a blend cancels out). Returns it."""
    _k.normalise(img)
    return img


def turn_normals(normals: np.ndarray, turns: np.ndarray) -> np.ndarray:
    """(k, 3) tangent-space normals with their (x, y) turned by ``turns`` (k, 2, 2), made unit
    ((0, 0, 1) where nothing is left)."""
    out = np.asarray(normals, dtype=np.float32).copy()
    out[:, :2] = np.einsum("kij,kj->ki", turns, normals[:, :2])
    length = np.linalg.norm(out, axis=1)
    ok = length > ZERO_LENGTH
    out[ok] /= length[ok, None]
    out[~ok] = (0.0, 0.0, 1.0)
    return out
