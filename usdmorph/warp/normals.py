"""Tangent-space normal maps through the shared map: each warped normal turned into the
shared map's tangent frame, and blends of unit vectors made unit again.
"""

from __future__ import annotations

import numba
import numpy as np

from ..tolerances import SINGULAR_ST_FRAME, ZERO_LENGTH
from ..triangles import edge_matrix, inverse_2x2
from .coverage import Coverage


def tangent_turns(shared_tri_st: np.ndarray, input_tri_st: np.ndarray) -> np.ndarray:
    """(t, 2, 2) per triangle: the orthogonal part (polar decomposition) of the map from the
    input's st to the shared st, a rotation or, where the shared map mirrors the triangle, a
    reflection. A tangent-space normal's (x, y) turns with it: the tangent frame follows
    d P / d st, so if st' = J st then (x', y') = U (x, y). Identity where a triangle is flat."""
    inv, ok = inverse_2x2(edge_matrix(np.asarray(input_tri_st, dtype=np.float64)), tol=SINGULAR_ST_FRAME)
    j = np.einsum("tij,tjk->tik", edge_matrix(np.asarray(shared_tri_st, dtype=np.float64)), inv)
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


@numba.njit(cache=True, nogil=True, parallel=True)
def _reframe(img, tri_id, offsets, has_offsets, u):
    h, w = tri_id.shape
    for y in numba.prange(h):
        for x in range(w):
            k = tri_id[y, x]
            if k < 0 and has_offsets:
                k = tri_id[y + offsets[y, x, 0], x + offsets[y, x, 1]]
            nx, ny, nz = img[y, x, 0], img[y, x, 1], img[y, x, 2]
            if k >= 0:
                nx, ny = u[k, 0, 0] * nx + u[k, 0, 1] * ny, u[k, 1, 0] * nx + u[k, 1, 1] * ny
            norm = np.sqrt(nx * nx + ny * ny + nz * nz)
            if norm > ZERO_LENGTH:
                img[y, x, 0], img[y, x, 1], img[y, x, 2] = nx / norm, ny / norm, nz / norm
            else:
                img[y, x, 0], img[y, x, 1], img[y, x, 2] = 0.0, 0.0, 1.0


def reframe_normals(normals: np.ndarray, coverage: Coverage, input_tri_st: np.ndarray) -> np.ndarray:
    """A warped tangent-space normal map (h, w, 3), values in [-1, 1], re-expressed in the shared
    map's tangent frames (``tangent_turns`` of each texel's triangle; a gutter texel takes its
    nearest covered texel's) and renormalised, in place. Returns it."""
    if coverage.tri_st is None:
        raise ValueError("reframing normals needs the coverage's shared-map triangles")
    u = tangent_turns(coverage.tri_st, input_tri_st)
    offsets = coverage.gutter_offsets
    _reframe(normals, coverage.tri_id, offsets if offsets is not None else np.zeros((1, 1, 2), np.int32),
             offsets is not None, u)
    return normals


@numba.njit(cache=True, nogil=True, parallel=True)
def _normalise(img):
    for y in numba.prange(img.shape[0]):
        for x in range(img.shape[1]):
            n = np.sqrt(img[y, x, 0] ** 2 + img[y, x, 1] ** 2 + img[y, x, 2] ** 2)
            if n > ZERO_LENGTH:
                for c in range(3):
                    img[y, x, c] /= n
            else:
                img[y, x, 0], img[y, x, 1], img[y, x, 2] = 0.0, 0.0, 1.0


def normalise(img: np.ndarray) -> np.ndarray:
    """Unit vectors (h, w, 3), in place ((0, 0, 1) where a blend cancels out). Returns it."""
    _normalise(img)
    return img

