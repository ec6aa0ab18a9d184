"""The end surface brought onto the target both ways (issue 26).

The proxy's fit (``fit.py``) bends the source with 2,500 nodes: a target detail smaller than a
node's cell (a crown's spikes, a groove, a lip) is not followed, and projecting each vertex onto
the target then leaves it out (the last frame is not the target) and folds triangles where
neighbours land on different sides of it. Two dense stages, on every source vertex, follow:

1. ``arap_fit``: the fitted surface bent further onto the target, both ways (each vertex drawn to
   its closest target point, each target sample to its closest point on the surface), as rigidly
   as the source's own local shape allows (as-rigid-as-possible: Sorkine and Alexa 2007, with the
   source, not the proxy's fit, as the rest shape, so the fit's crumples are ironed out), the
   stiffness softened step by step;
2. ``pull``: after the projection, the vertices slide over the target: the corners of the end
   triangle closest to each target sample drawn towards it, the displacement smooth over the
   source's edges, projected again each step, until 99 % of the target's area lies within the
   tolerance of the end surface (``--end-tolerance``) or the steps run out.

``against_target`` is the measure of faces that keep their side: an end triangle counts when
every target triangle near the target's point under it faces the other way.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg

from ..mesh import by_corner, triangle_edges
from ..tolerances import TINY
from .regions import closest as regions_closest
from .surface import Surface

#: target samples per end vertex (at least); in the bend, a pair (vertex and target point, or
#: target sample and surface point) whose normals' dot product is at most ``FACING`` is left out
SAMPLES_PER_VERTEX = 2.0
FACING = 0.3
#: a connected part of the target no point of the fitted surface comes this close to (share of
#: the diagonal) is left to the fit's judgement: not reached by tearing the source towards it
NEAR = 0.05
#: the as-rigid-as-possible stage's stiffness (against one vertex's data), softened, and the
#: steps at each
ARAP_STIFFNESS = (3.0, 1.0, 0.3, 0.1)
ARAP_INNER = 3
#: the bend's anchor of each vertex to where the proxy's fit put it (against one vertex's data)
ANCHOR = 0.02


def _edges(tris: np.ndarray) -> np.ndarray:
    e = np.sort(by_corner(triangle_edges(tris)), axis=1)
    return np.unique(e, axis=0)


def against_target(end: Surface, target: Surface, tolerance: float = 0.002, flip: bool | None = None) -> np.ndarray:
    """(t,) bool: the end triangle faces against every triangle of ``target`` near the target's
    point closest to its centre (within ``tolerance`` of the target's diagonal, exactly: the
    candidates a ball query finds are measured to the triangle), so a thin wall,
    a rim or a crease, where the triangle under it may face the other way while one beside it
    faces its way, does not count. The target's winding as a whole is reconciled first
    (``flip``: None to find it, ``wound_against``)."""
    from scipy.spatial import cKDTree

    if flip is None:
        flip = wound_against(end, target)
    sign = -1.0 if flip else 1.0
    centres = end.points[end.tris].mean(axis=1)
    hit = target.closest(centres)
    dots = sign * np.einsum("td,td->t", end.normals, target.normals[hit.tri])
    out = (dots < 0) & (end.areas > 0)
    suspect = np.nonzero(out)[0]
    if not len(suspect):
        return out
    t_centres = target.points[target.tris].mean(axis=1)
    reach_ = np.linalg.norm(target.points[target.tris] - t_centres[:, None], axis=2).max(axis=1)
    near = tolerance * target.diagonal
    ok = np.zeros(len(suspect), bool)
    points, normals = hit.point[suspect], end.normals[suspect]
    cut = float(np.quantile(reach_, 0.9))
    for group in (np.nonzero(reach_ <= cut)[0], np.nonzero(reach_ > cut)[0]):  # the few large triangles apart
        if not len(group):
            continue
        lists = cKDTree(t_centres[group]).query_ball_point(points, near + float(reach_[group].max()))
        sizes = np.fromiter((len(v) for v in lists), np.int64, len(lists))
        cand = group[np.fromiter((j for v in lists for j in v), np.int64, int(sizes.sum()))]
        owner = np.repeat(np.arange(len(suspect)), sizes)
        close = np.linalg.norm(t_centres[cand] - points[owner], axis=1) - reach_[cand] <= near  # may be
        close[close] = _distance_to_triangles(points[owner[close]], target.points[target.tris[cand[close]]]) <= near
        facing = sign * np.einsum("kd,kd->k", target.normals[cand], normals[owner]) > 0
        ok |= np.bincount(owner, close & facing, len(suspect)) > 0
    out[suspect[ok]] = False
    return out


def _distance_to_triangles(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(k,) the distance from each point ``p`` (k, 3) to its triangle ``tri`` (k, 3, 3): to the
    foot on the plane where it falls inside, else to the nearest edge."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    nn = (n * n).sum(axis=1)
    flat = nn > TINY
    foot = p - np.where(flat, ((p - a) * n).sum(axis=1) / np.where(flat, nn, 1.0), 0.0)[:, None] * n
    inside = flat.copy()
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(v - u, foot - u) * n).sum(axis=1) >= 0
    d = np.where(inside, np.linalg.norm(p - foot, axis=1), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        t = np.clip(((p - u) * e).sum(axis=1) / np.maximum((e * e).sum(axis=1), TINY), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(p - (u + t[:, None] * e), axis=1))
    return d


def wound_against(end: Surface, target: Surface) -> bool:
    """The target's faces are wound the other way round from the end surface's, as a whole
    (more than half the end's area faces against the target triangle under its centre)."""
    hit = target.closest(end.points[end.tris].mean(axis=1))
    against = np.einsum("td,td->t", end.normals, target.normals[hit.tri]) < 0
    return bool(end.areas @ against > 0.5 * end.areas.sum())


def _cotan_edges(points: np.ndarray, tris: np.ndarray):
    """(edges (E, 2), weights (E,)): each edge's cotangent weight on ``points`` (clamped to a
    small positive share of the mean, so an obtuse pair does not turn it negative)."""
    p = points[tris]
    cots = []
    for k in range(3):  # the angle at corner k faces the edge (k+1, k+2)
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        cots.append((a * b).sum(axis=1) / np.maximum(cross, TINY))
    e = np.concatenate([tris[:, [1, 2]], tris[:, [2, 0]], tris[:, [0, 1]]])
    w = 0.5 * np.concatenate(cots)
    e = np.sort(e, axis=1)
    u, inv = np.unique(e, axis=0, return_inverse=True)
    w = np.bincount(inv.ravel(), w, len(u))
    floor = 0.05 * max(float(np.mean(np.abs(w))), TINY)
    return u, np.clip(w, floor, 1e3 * floor)


def arap_fit(fitted: np.ndarray, tris: np.ndarray, target: Surface, fixed: np.ndarray | None = None,
             progress=None, rest: np.ndarray | None = None, regions=None) -> tuple[np.ndarray, dict]:
    """The fitted surface bent further onto ``target``, both ways, as rigidly as it can be
    locally (as-rigid-as-possible, Sorkine and Alexa 2007, with closest points as data): every
    vertex drawn to its closest point on the target and every target sample to its closest
    point on the surface, the stiffness softened step by step. The vertices are free in space
    (not yet on the target), so the local shape is kept where the data pull it apart."""
    n = len(fitted)
    centre, size = target.points.mean(axis=0), max(target.diagonal, TINY)
    tgt = Surface((target.points - centre) / size, target.tris)
    start = (fitted - centre) / size
    rest = start if rest is None else (rest - centre) / size
    edges, w = _cotan_edges(rest, tris)
    w = w / max(float(w.mean()), TINY)
    i, j = edges[:, 0], edges[:, 1]
    wm = sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
    lap = (sp.diags(np.asarray(wm.sum(axis=1)).ravel()) - wm).tocsr()
    d_rest = rest[i] - rest[j]
    samples, weights = tgt.samples(int(SAMPLES_PER_VERTEX * n), seed=7)
    s_tri = tgt.closest(samples).tri
    sign = -1.0 if wound_against(Surface(start, tris), tgt) else 1.0
    s_normal = sign * tgt.normals[s_tri]
    per_sample = weights * n  # about 1 per sample when there are as many samples as vertices
    near = _Near(regions, tris, n)
    reachable = _reachable(tgt, s_tri, near.to_surface(Surface(start, tris), samples, s_tri).distance)
    x = start.copy()
    steps = 0
    for alpha in ARAP_STIFFNESS:
        for _ in range(ARAP_INNER):
            steps += 1
            if progress is not None:
                progress(steps)
            # local: the rotation per vertex that best turns its rest edges into its current ones
            d_now = x[i] - x[j]
            cov = np.zeros((n, 3, 3))
            outer = w[:, None, None] * np.einsum("ea,eb->eab", d_rest, d_now)
            np.add.at(cov, i, outer)
            np.add.at(cov, j, outer)
            u_, _s, vt = np.linalg.svd(cov)
            rot = np.einsum("nab,nbc->nca", u_, vt)  # R = V U^T
            bad = np.linalg.det(rot) < 0
            if bad.any():
                u_[bad, :, 2] *= -1
                rot[bad] = np.einsum("nab,nbc->nca", u_[bad], vt[bad])
            # global: the positions, with the data
            half = 0.5 * w[:, None] * np.einsum("eab,eb->ea", rot[i] + rot[j], d_rest)
            b = np.zeros((n, 3))
            np.add.at(b, i, half)
            np.add.at(b, j, -half)
            surf = Surface(x, tris)
            v_hit = near.to_target(tgt, x)
            vn = surf.vertex_normals()
            v_ok = (np.einsum("nd,nd->n", vn, sign * tgt.normals[v_hit.tri]) > FACING) & (v_hit.distance <= NEAR)
            s_hit = near.to_surface(surf, samples, s_tri)
            s_ok = (np.einsum("sd,sd->s", surf.normals[s_hit.tri], s_normal) > FACING) & reachable
            rows = np.repeat(np.nonzero(s_ok)[0], 3)
            pull = sp.csr_matrix((s_hit.bary[s_ok].ravel(), (rows, tris[s_hit.tri[s_ok]].ravel())),
                                 shape=(len(samples), n))
            wp = sp.diags(per_sample * s_ok * 0.5)
            hold = v_ok * 0.5
            if fixed is not None:
                hold = np.where(fixed, 1e4, hold)
                v_target = np.where(fixed[:, None], x, v_hit.point)
            else:
                v_target = v_hit.point
            # and a light anchor to where the fit put each vertex: a part the surfaces do not hold
            # in place (a lid turned about its axis) does not drift from step to step
            a = (alpha * lap + pull.T @ wp @ pull + sp.diags(hold + ANCHOR)).tocsr()
            rhs = alpha * b + pull.T @ (wp @ samples) + hold[:, None] * v_target + ANCHOR * start
            x = _solve(a, rhs, x)
    return x * size + centre, {"arap_steps": steps}


class _Near:
    """Closest points asked within regions (``regions.py``) when there are some: a source vertex
    on its part's namesake, a target sample on the source part that goes onto its part."""

    def __init__(self, regions, tris: np.ndarray, n: int):
        self.regions = regions
        self.vertex = regions.vertex_labels(tris, n) if regions is not None else None
        self.cache: dict = {}

    def to_target(self, target: Surface, points: np.ndarray):
        if self.regions is None:
            return target.closest(points)
        return regions_closest(target, points, self.vertex, self.regions.target, self.cache)

    def to_surface(self, surface: Surface, samples: np.ndarray, sample_tri: np.ndarray):
        if self.regions is None:
            return surface.closest(samples)
        return regions_closest(surface, samples, self.regions.target[sample_tri], self.regions.source)


def _reachable(target: Surface, sample_tri: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """(m,) bool: the target samples on a connected part of the target that the surface comes
    within ``NEAR`` of somewhere. The dense stages reach every detail of such a part (a spike
    grows out of what the fit reached), but not a part the fit left far away: stepping towards
    it a little each step, the surface would be torn across the gap."""
    from scipy.sparse.csgraph import connected_components

    t = len(target.tris)
    incidence = sp.csr_matrix((np.ones(3 * t), (np.repeat(np.arange(t), 3), target.tris.ravel())),
                              shape=(t, len(target.points)))
    _count, part = connected_components(incidence @ incidence.T, directed=False)
    near = np.unique(part[sample_tri[distance <= NEAR]])
    return np.isin(part[sample_tri], near)


def _solve(a: sp.csc_matrix, b: np.ndarray, start: np.ndarray) -> np.ndarray:
    """``a`` (symmetric positive definite) solved for each column of ``b`` by conjugate gradients
    from ``start``, Jacobi-preconditioned."""
    inv = sp.diags(1.0 / np.maximum(a.diagonal(), TINY))
    out = np.empty_like(b)
    for k in range(b.shape[1]):
        out[:, k] = cg(a, b[:, k], x0=start[:, k], rtol=1e-8, maxiter=2000, M=inv)[0]
    return out


#: the pull's stiffness of the displacement over the source's edges, per step (against one
#: sample's pull), each vertex's hold on its place, and the least dot product of the normals of a
#: sample and the end triangle it pulls (a triangle bridging a groove still pulled into it)
PULL_STIFFNESS = (1.0, 0.5, 0.25, 0.25, 0.25, 0.25)
PULL_HOLD = 0.05
PULL_FACING = -0.2


def pull(end: np.ndarray, tris: np.ndarray, target: Surface, fixed: np.ndarray | None = None,
         tolerance: float = 0.002, regions=None, progress=None):
    """``end`` (vertices on ``target``) slid over the target so that each target sample has an
    end triangle on it: the corners of the end triangle closest to a sample pulled towards it,
    the displacement kept smooth over the source's edges, the result projected onto the target
    each step; (the vertices, figures)."""
    n = len(end)
    centre, size = target.points.mean(axis=0), max(target.diagonal, TINY)
    tgt = Surface((target.points - centre) / size, target.tris)
    x = (end - centre) / size
    edges = _edges(tris)
    inc = sp.csr_matrix((np.concatenate([np.ones(len(edges)), -np.ones(len(edges))]),
                         (np.tile(np.arange(len(edges)), 2), np.concatenate([edges[:, 0], edges[:, 1]]))),
                        shape=(len(edges), n))
    lap = (inc.T @ inc).tocsr()
    samples, weights = tgt.samples(int(SAMPLES_PER_VERTEX * n), seed=7)
    s_tri = tgt.closest(samples).tri
    sign = -1.0 if wound_against(Surface(x, tris), tgt) else 1.0
    s_normal = sign * tgt.normals[s_tri]
    per_sample = weights * len(samples)
    hold = np.full(n, PULL_HOLD)  # to where the pull started: no drift from step to step
    first = x.copy()
    if fixed is not None:
        hold[fixed] = 1e4
    near = _Near(regions, tris, n)
    reachable = _reachable(tgt, s_tri, near.to_surface(Surface(x, tris), samples, s_tri).distance)
    steps, p99 = 0, 0.0
    for alpha in PULL_STIFFNESS:
        surf = Surface(x, tris)
        hit = near.to_surface(surf, samples, s_tri)
        p99 = _quantile(hit.distance, weights, 0.99)
        if p99 <= tolerance:
            break
        steps += 1
        if progress is not None:
            progress(steps)
        ok = (np.einsum("sd,sd->s", surf.normals[hit.tri], s_normal) > PULL_FACING) & reachable
        rows = np.repeat(np.nonzero(ok)[0], 3)
        pm = sp.csr_matrix((hit.bary[ok].ravel(), (rows, tris[hit.tri[ok]].ravel())), shape=(len(samples), n))
        wp = sp.diags(per_sample * ok)
        a = (alpha * lap + pm.T @ wp @ pm + sp.diags(hold)).tocsr()
        rhs = alpha * (lap @ x) + pm.T @ (wp @ samples) + hold[:, None] * first
        moved = near.to_target(tgt, _solve(a, rhs, x)).point
        if fixed is not None:
            moved[fixed] = x[fixed]
        x = moved
    else:
        p99 = _quantile(near.to_surface(Surface(x, tris), samples, s_tri).distance, weights, 0.99)
    return x * size + centre, {"pull_steps": steps, "pulled_p99": round(p99, 6)}


def _quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    order = np.argsort(values)
    cum = np.cumsum(weights[order]) / max(float(weights.sum()), TINY)
    return float(values[order][min(int(np.searchsorted(cum, q)), len(order) - 1)]) if len(order) else 0.0
