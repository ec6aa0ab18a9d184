"""A locally injective layout of one chart from its 3D surface: Tutte's embedding (every
triangle positive, none degenerate, for a chart that is a disc) relaxed by SLIM (Rabinovich,
Lipman, Sorkine-Hornung 2017, "Scalable Locally Injective Mappings"), which lowers the
symmetric Dirichlet distortion while keeping every triangle positive. libigl's MPL-2.0 core
(``igl.slim_*``) does the relaxation.

Used for the charts whose two input pieces are bad in different places (one folds, the other
collapses triangles), where the better piece alone would leave the whole map with more faults
than the better input map has (``shared_map.build_arap``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from ..tolerances import TINY
from ..triangles import signed_areas

#: SLIM iterations (each keeps every triangle positive; most of the gain comes early)
SLIM_ITERATIONS = 12


def _disc(tris: np.ndarray, count: int) -> np.ndarray | None:
    """The boundary loop of a chart that is a disc (one loop, Euler characteristic 1), else None."""
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    unique = np.unique(edges, axis=0)
    used = len(np.unique(tris))
    if used != count or used - len(unique) + len(tris) != 1:
        return None
    import igl  # loaded only when a chart is laid out afresh (0.4 s)

    loops = igl.boundary_loop_all(np.ascontiguousarray(tris, dtype=np.int64))
    if len(loops) != 1 or len(loops[0]) < 3:
        return None
    return np.asarray(loops[0], dtype=np.int64)


def tutte(tris: np.ndarray, count: int, loop: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(count, 2): the boundary on a circle by arc length, every inner vertex the mean of its
    neighbours (uniform weights: injective on a disc)."""
    seg = np.linalg.norm(points[np.roll(loop, -1)] - points[loop], axis=1)
    angle = 2 * np.pi * np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / max(seg.sum(), TINY)
    out = np.zeros((count, 2))
    out[loop] = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    adj = sp.coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                        shape=(count, count)).tocsr()
    lap = sp.diags(np.asarray(adj.sum(axis=1)).ravel()) - adj
    inner = np.setdiff1d(np.arange(count), loop)
    if len(inner):
        rhs = -lap[inner][:, loop] @ out[loop]
        out[inner] = np.asarray(spsolve(lap[inner][:, inner].tocsc(), rhs)).reshape(len(inner), 2)
    return out


def untangle(points: np.ndarray, tris: np.ndarray) -> np.ndarray | None:
    """(count, 2) a locally injective layout of the chart (``points`` (count, 3) per UV value,
    ``tris`` (t, 3) local), in the surface's units; None when the chart is not a disc or a
    triangle of it has no area in 3D."""
    count = len(points)
    p = points[tris]
    if np.any(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) <= TINY):
        return None
    loop = _disc(tris, count)
    if loop is None:
        return None
    import igl

    start = tutte(tris, count, loop, points)
    f = np.asfortranarray(tris, dtype=np.int32)
    if np.any(signed_areas(start[tris]) <= 0):  # the loop ran clockwise: mirror so every triangle is positive
        start[:, 1] *= -1
    data = igl.slim_precompute(np.asfortranarray(points, dtype=np.float64), f, np.asfortranarray(start),
                               igl.MappingEnergyType.SYMMETRIC_DIRICHLET, np.zeros(0, dtype=np.int32),
                               np.zeros((0, 2), order="F"), 0.0)
    return np.asarray(igl.slim_solve(data, SLIM_ITERATIONS))[:, :2]


def fit_onto(layout: np.ndarray, tris: np.ndarray, like: np.ndarray) -> np.ndarray:
    """``layout`` turned, scaled and moved onto ``like`` (the chart as it was) by least squares,
    mirrored first when ``like`` runs the other way round (a mirrored chart keeps its side)."""
    out = layout.copy()
    if signed_areas(like[tris]).sum() < 0:
        out[:, 1] *= -1
    a, b = out - out.mean(axis=0), like - like.mean(axis=0)
    u, sig, vt = np.linalg.svd(b.T @ a)
    d = np.array([1.0, np.sign(np.linalg.det(u @ vt)) or 1.0])
    r = (u * d) @ vt
    var = float((a * a).sum())
    scale = float((sig * d).sum() / var) if var > TINY else 1.0
    return scale * a @ r.T + like.mean(axis=0)
