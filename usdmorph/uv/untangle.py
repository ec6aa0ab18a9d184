"""A locally injective layout of one piece of a chart from its 3D surface: Tutte's embedding
(every triangle positive, none degenerate, on a disc) relaxed by SLIM (Rabinovich, Lipman,
Sorkine-Hornung 2017, "Scalable Locally Injective Mappings"), which lowers the symmetric
Dirichlet distortion while keeping every triangle positive. libigl's MPL-2.0 core
(``igl.slim_*``) does the relaxation.

A piece that is a disc with holes is made a disc for both steps by closing each hole with a fan
around a new vertex (so the holes stay open and apart), and a vertex where the piece pinches
(two fans of triangles meeting only there) is split into one vertex per fan first. A piece with
a handle is left alone.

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


def edge_pieces(tris: np.ndarray) -> tuple[int, np.ndarray]:
    """(count, (t,) piece of each triangle): triangles joined through shared edges. A chart is
    joined through shared values, so two discs that touch at one corner are one chart of two
    pieces, each laid out on its own."""
    from scipy.sparse.csgraph import connected_components

    from ..mesh import triangle_adjacency

    indptr, indices = triangle_adjacency(tris)
    graph = sp.csr_matrix((np.ones(len(indices), dtype=np.int8), indices, indptr), shape=(len(tris), len(tris)))
    return connected_components(graph, directed=False)


def _boundary(tris: np.ndarray) -> np.ndarray | None:
    """(b, 2) the boundary edges, directed as their triangle runs; None where an edge has more
    than two triangles or two running the same way (not a surface with a side)."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    key = np.sort(e, axis=1)
    _u, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    if np.any(counts > 2):
        return None
    directed, dcount = np.unique(e, axis=0, return_counts=True)
    if np.any(dcount > 1):
        return None
    return e[counts[inv] == 1]


def _loops(edges: np.ndarray) -> list[np.ndarray] | None:
    """The boundary edges walked into closed loops (each vertex on the boundary once); None
    where a vertex meets the boundary twice (a pinch)."""
    nxt = {}
    for a, b in edges.tolist():
        if a in nxt:
            return None
        nxt[a] = b
    loops, seen = [], set()
    for start in nxt:
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen:
            seen.add(v)
            loop.append(v)
            v = nxt.get(v)
            if v is None:
                return None
        if v != start:
            return None
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def _filled(points: np.ndarray, tris: np.ndarray, like: np.ndarray | None):
    """The chart made a disc: (points, tris, outer loop) with every other boundary loop (a
    hole) closed by a fan around a new vertex at its centre; None when the chart is not a disc
    with holes (more than one piece, a handle, a pinch). The outer loop is the one enclosing
    the most area in ``like`` (the chart as it is laid out now), else the longest in 3D."""
    count = len(points)
    if len(np.unique(tris)) != count:
        return None
    edges = _boundary(tris)
    if edges is None or len(edges) < 3:
        return None
    loops = _loops(edges)
    if not loops:
        return None
    n_edges = len(np.unique(np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1), axis=0))
    if count - n_edges + len(tris) != 2 - len(loops):  # genus 0: a disc with len(loops) - 1 holes
        return None
    if like is not None:
        size = [abs(float(np.sum(like[lp, 0] * np.roll(like[lp, 1], -1) - np.roll(like[lp, 0], -1) * like[lp, 1])))
                for lp in loops]
    else:
        size = [float(np.linalg.norm(points[np.roll(lp, -1)] - points[lp], axis=1).sum()) for lp in loops]
    outer = int(np.argmax(size))
    extra_points, extra_tris = [], []
    for i, lp in enumerate(loops):
        if i == outer:
            continue
        centre = count + len(extra_points)
        extra_points.append(points[lp].mean(axis=0))
        # the loop runs as its triangles' edges do; the fan runs each edge the other way
        extra_tris.append(np.stack([np.roll(lp, -1), lp, np.full(len(lp), centre)], axis=1))
    if extra_points:
        points = np.concatenate([points, np.asarray(extra_points)])
        tris = np.concatenate([tris] + extra_tris)
    return points, tris, loops[outer]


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


def split_pinches(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(tris, origin): the piece with every vertex where separate fans of triangles meet (a
    pinch, joined only through that corner) made one vertex per fan; ``origin`` (n,) is each new
    vertex's old index."""
    from scipy.sparse.csgraph import connected_components

    t = len(tris)
    corner = np.arange(3 * t).reshape(t, 3)
    # the corners at both ends of an edge that two triangles share are one vertex
    e = np.concatenate([np.stack([tris[:, i], tris[:, (i + 1) % 3], corner[:, i], corner[:, (i + 1) % 3]], axis=1)
                        for i in range(3)])
    swap = e[:, 0] > e[:, 1]
    e[swap] = e[swap][:, [1, 0, 3, 2]]
    order = np.lexsort((e[:, 1], e[:, 0]))
    e = e[order]
    same = np.all(e[1:, :2] == e[:-1, :2], axis=1)
    a, b = e[:-1][same], e[1:][same]
    rows = np.concatenate([a[:, 2], a[:, 3]])
    cols = np.concatenate([b[:, 2], b[:, 3]])
    graph = sp.coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * t, 3 * t))
    n_fans, fan = connected_components(graph, directed=False)
    fan_origin = np.zeros(n_fans, dtype=np.int64)
    fan_origin[fan] = tris.reshape(-1)
    # a point's first fan keeps its index; any further fan is a new point after the others
    order = np.argsort(fan_origin, kind="stable")
    first = np.ones(n_fans, dtype=bool)
    first[order[1:]] = fan_origin[order[1:]] != fan_origin[order[:-1]]
    count = int(tris.max(initial=-1)) + 1
    index = np.where(first, fan_origin, 0)
    index[~first] = count + np.arange(int((~first).sum()))
    origin = np.concatenate([np.arange(count), fan_origin[~first]])
    return index[fan].reshape(t, 3), origin


def untangle(points: np.ndarray, tris: np.ndarray, like: np.ndarray | None = None):
    """A locally injective layout of one piece of a chart (``points`` (count, 3) per UV value,
    ``tris`` (t, 3) local), in the surface's units: a disc, or a disc with holes (each closed
    by a fan for the solve and opened again, so the holes stay apart). A vertex where the
    piece pinches is split first, one per fan. Returns (layout (n, 2), tris (t, 3) in the
    layout's vertices, origin (n,) the local vertex each came from), or None when the piece
    is none of these or a triangle of it has no area in 3D. ``like``: the piece as it is laid
    out now, which tells its outer boundary from its holes."""
    p = points[tris]
    if np.any(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) <= TINY):
        return None
    tris, origin = split_pinches(tris)
    points = points[origin]
    count = len(points)
    disc = _filled(points, tris, None if like is None else like[origin])
    if disc is None:
        return None
    full_points, full_tris, loop = disc
    fp = full_points[full_tris[len(tris):]]
    if np.any(np.linalg.norm(np.cross(fp[:, 1] - fp[:, 0], fp[:, 2] - fp[:, 0]), axis=1) <= TINY):
        return None  # a hole with no area to close it by
    import igl  # loaded only when a chart is laid out afresh (0.4 s)

    start = tutte(full_tris, len(full_points), loop, full_points)
    if np.any(signed_areas(start[full_tris]) <= 0):  # the loop ran clockwise: mirror so every triangle is positive
        start[:, 1] *= -1
    if np.any(signed_areas(start[full_tris]) <= 0):
        return None  # not embedded (float rounding on a huge fan): nothing for SLIM to start from
    f = np.asfortranarray(full_tris, dtype=np.int32)
    data = igl.slim_precompute(np.asfortranarray(full_points, dtype=np.float64), f, np.asfortranarray(start),
                               igl.MappingEnergyType.SYMMETRIC_DIRICHLET, np.zeros(0, dtype=np.int32),
                               np.zeros((0, 2), order="F"), 0.0)
    return np.asarray(igl.slim_solve(data, SLIM_ITERATIONS))[:count, :2], tris, origin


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
