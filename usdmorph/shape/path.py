"""The shape's path over time: the points at every frame between the source and the target.

``linear`` is the thesis's eq. 3.12 (two point samples; USD interpolates between them), which
shrinks anything that turns. ``arap`` (see shared/method.md, "Beyond the thesis") interpolates
each face's deformation instead of its corners:

1. per face the frame E = [e1, e2, n] of the source and of the target (n scaled by
   1/sqrt(|e1 x e2|), so it stretches like the face), and J = E_tgt E_src^-1;
2. polar decomposition by SVD, J = R S; a face with det J <= 0 is inverted by the target;
3. R as a rotation vector, its branch (r + 2 pi k r/|r|) chosen consistently across
   neighbouring faces by a breadth-first walk, so turns past 180 degrees stay whole;
4. J(t) = exp(t log R) exp(t log S), the stretch interpolated in log space;
5. each face's edges at t: the triangle whose edge lengths lie on the straight path between
   the ends' lengths, turned in the plane of the triangle J(t) e_src to fit it best. The
   stretch's log path alone shortens a sheared edge mid-way (a twisted bar's cross-sections
   and caps: 4.5 % of the volume lost at 270 degrees, against 1.8 % so);
6. per frame, one least-squares solve for the points from those edge vectors (each face's
   edges weighted by its area; the matrix is the same at every frame: factored once), the
   centroid on the linear path, the ends exactly the source's and the target's points.

numpy, scipy and the compiled loops of ``_kernels/path.py``; points (n, 3) float64, triangles
(t, 3) point indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels import charts as _kc
from .._kernels import path as _k
from ..mesh import is_closed, triangle_adjacency, triangle_edges
from ..tolerances import ZERO_LENGTH


@dataclass(frozen=True)
class FaceDeformation:
    """Per triangle the source -> target deformation, split for interpolation."""

    rotvec: np.ndarray  # (t, 3) rotation vectors, branches consistent across neighbours
    stretch_axes: np.ndarray  # (t, 3, 3) V of S = V diag(sigma) V^T
    log_sigma: np.ndarray  # (t, 3) log of the stretches
    inverted: np.ndarray  # (t,) bool: det J <= 0 (the target turns the face inside out)


def face_frames(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """(t, 3, 3) per triangle the columns e1, e2 and its normal scaled by 1 / sqrt(|e1 x e2|)."""
    p = points[tris]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    n = np.cross(e1, e2)
    length = np.linalg.norm(n, axis=1)
    n = n / np.sqrt(np.maximum(length, ZERO_LENGTH))[:, None]
    return np.stack([e1, e2, n], axis=2)


def _consistent_branches(rotvec: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Rotation vectors r + 2 pi k r/|r| (k in -2..2) chosen so that neighbours differ least:
    a breadth-first walk from the least-turned face of each connected piece, each face against
    the face it was reached from (``_kernels.path.walk_branches``)."""
    angle = np.linalg.norm(rotvec, axis=1)
    axis = np.where(angle[:, None] > ZERO_LENGTH, rotvec / np.maximum(angle, ZERO_LENGTH)[:, None], 0.0)
    indptr, indices = triangle_adjacency(tris)
    seeds = np.argsort(angle, kind="stable").astype(np.int64)  # each piece's root: its least-turned face
    order, parent = _kc.breadth_first(indptr, indices, seeds, np.ones(len(rotvec), dtype=np.bool_))
    out = rotvec.copy()
    _k.walk_branches(order, parent, rotvec, axis, out)
    return out


def face_deformation(source: np.ndarray, target: np.ndarray, tris: np.ndarray) -> FaceDeformation:
    """Each face's J = E_tgt E_src^-1 as a rotation (consistent branches) and a stretch."""
    from scipy.spatial.transform import Rotation

    es, et = face_frames(source, tris), face_frames(target, tris)
    det_s = np.linalg.det(es)
    regular = np.abs(det_s) > ZERO_LENGTH * np.maximum(np.abs(es).max(axis=(1, 2)) ** 3, ZERO_LENGTH)
    inv = np.empty_like(es)
    inv[regular] = np.linalg.inv(es[regular])
    inv[~regular] = np.linalg.pinv(es[~regular])  # a face of no area: the least-squares frame
    j = np.einsum("tij,tjk->tik", et, inv)
    u, s, vt = np.linalg.svd(j)
    det = np.linalg.det(j)
    flip = np.linalg.det(u @ vt) < 0  # a reflection: take the nearest rotation and a negative stretch
    u[flip, :, 2] *= -1
    s[flip, 2] *= -1
    rot = u @ vt
    v = np.transpose(vt, (0, 2, 1))
    rotvec = _consistent_branches(Rotation.from_matrix(rot).as_rotvec(), tris)
    return FaceDeformation(rotvec=rotvec, stretch_axes=v, log_sigma=np.log(np.maximum(np.abs(s), ZERO_LENGTH)),
                           inverted=det <= 0)


def _jacobians(d: FaceDeformation, t: float) -> np.ndarray:
    """(t, 3, 3) each face's J(t) = exp(t log R) exp(t log S)."""
    out = np.empty((len(d.rotvec), 3, 3))
    _k.face_jacobians(d.rotvec, d.stretch_axes, d.log_sigma, float(t), out)
    return out


class ArapPath:
    """The rotation-aware path between two poses of one mesh: ``at(t)`` for t in [0, 1]."""

    def __init__(self, source: np.ndarray, target: np.ndarray, tris: np.ndarray):
        from scipy.sparse import coo_matrix
        from scipy.sparse.linalg import splu

        self.source = np.asarray(source, dtype=np.float64)
        self.target = np.asarray(target, dtype=np.float64)
        self.tris = np.asarray(tris, dtype=np.int64)
        n = len(self.source)
        p = self.source[self.tris]
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        self.weight = np.maximum(area, ZERO_LENGTH) / max(float(area.mean()), ZERO_LENGTH)
        # the three edges of each face: (tail, head), and their source vectors
        edges = triangle_edges(self.tris).reshape(-1, 2)
        self.tail, self.head = np.ascontiguousarray(edges[:, 0]), np.ascontiguousarray(edges[:, 1])
        self.edges = (self.source[self.tris[:, [1, 2, 0]]] - self.source[self.tris[:, [0, 1, 2]]])  # (t, 3, 3)
        self.lengths = (np.linalg.norm(self.edges, axis=2),
                        np.linalg.norm(self.target[self.tris[:, [1, 2, 0]]] - self.target[self.tris[:, [0, 1, 2]]], axis=2))
        w = np.repeat(self.weight, 3)
        rows = np.concatenate([self.tail, self.head, self.tail, self.head])
        cols = np.concatenate([self.tail, self.head, self.head, self.tail])
        vals = np.concatenate([w, w, -w, -w])
        lap = coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsc()
        self.edge_weight = w  # the right-hand side: +w J e at each edge's head, -w J e at its tail
        self.used = np.unique(self.tris)
        self.pinned = int(self.used[0])
        keep = np.setdiff1d(self.used, [self.pinned])
        self.free = keep
        self.unused = np.setdiff1d(np.arange(n), self.used)
        # symmetric positive definite: a symmetric ordering keeps half the fill of the default.
        # SuperLU releases the GIL: the faces' deformations are split while it factors
        from concurrent.futures import ThreadPoolExecutor

        def factor():
            return (splu(lap[keep][:, keep].tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                         options={"SymmetricMode": True}) if len(keep) else None)

        with ThreadPoolExecutor(max_workers=1) as pool:
            solver = pool.submit(factor)
            self.deformation = face_deformation(self.source, self.target, self.tris)
            self.solver = solver.result()

    def samples(self, start: float, end: float, threads: int = 0) -> list:
        """[(time, points)] at every frame of the range. The frames are independent once the
        matrix is factored: ``threads`` of them at a time (0: the core count; numpy's batched
        products and SuperLU's solves release the GIL)."""
        import os
        from concurrent.futures import ThreadPoolExecutor

        from .. import _kernels

        frames = frames_of(start, end)
        workers = max(1, min(len(frames), threads or os.cpu_count() or 1))
        cap = _kernels.thread_count()  # the caller's kernel threads hold in the pool's threads too

        def frame(f):
            with _kernels.threads(cap):
                return self.at((f - start) / (end - start))

        with ThreadPoolExecutor(max_workers=workers) as pool:
            points = list(pool.map(frame, frames))
        return list(zip(frames, points))

    def at(self, t: float) -> np.ndarray:
        """(n, 3) the points at ``t`` (0: the source's, 1: the target's, exactly)."""
        if t <= 0.0:
            return self.source.copy()
        if t >= 1.0:
            return self.target.copy()
        j = _jacobians(self.deformation, t)
        n = len(self.source)
        b = np.zeros((n, 3))
        # +w e at heads, -w e at tails: e the face's edge J e with its length on the straight path
        _k.scatter_lerped_edges(j, self.edges, self.lengths[0], self.lengths[1], float(t), self.tail, self.head,
                              self.edge_weight, b)
        x = np.zeros((n, 3))
        if self.solver is not None:
            x[self.free] = self.solver.solve(b[self.free])
        linear = (1.0 - t) * self.source + t * self.target
        x[self.used] += (linear[self.used].mean(axis=0) - x[self.used].mean(axis=0))  # the centroid's linear path
        x[self.unused] = linear[self.unused]  # points no face uses follow the linear path
        return x


def frames_of(start: float, end: float) -> list[float]:
    """Every integer frame of the range, and the ends."""
    inner = [float(f) for f in range(int(np.floor(start)) + 1, int(np.ceil(end))) if start < f < end]
    return [float(start), *inner, float(end)]


def arap_samples(source: np.ndarray, target: np.ndarray, tris: np.ndarray, start: float, end: float,
                 threads: int = 0) -> list:
    """[(time, points)] at every frame of the range on the rotation-aware path."""
    return ArapPath(source, target, tris).samples(start, end, threads)


def thin_samples(samples: list, tolerance: float) -> list:
    """Drop samples that USD's linear interpolation between the kept neighbours reproduces
    within ``tolerance`` (a distance): greedy, from the first sample, keeping the ends."""
    if tolerance <= 0 or len(samples) <= 2:
        return list(samples)
    kept = [samples[0]]
    i = 0
    while i < len(samples) - 1:
        j = i + 1
        while j + 1 < len(samples) and _within(samples, i, j + 1, tolerance):
            j += 1
        kept.append(samples[j])
        i = j
    return kept


def _within(samples: list, a: int, b: int, tolerance: float) -> bool:
    (ta, pa), (tb, pb) = samples[a], samples[b]
    for t, p in samples[a + 1:b]:
        w = (t - ta) / (tb - ta)
        if np.linalg.norm((1 - w) * pa + w * pb - p, axis=1).max() > tolerance:
            return False
    return True


def path_figures(samples: list, tris: np.ndarray, closed: bool) -> dict:
    """Per sample the volume (closed meshes) and area against the linear interpolation of the
    ends' values, the edge-length deviation against lerped lengths (mean, p95), and the faces
    turned inside out against the source (det of the face's deformation <= 0)."""
    (t0, p0), (t1, p1) = samples[0], samples[-1]
    e0, e1 = _edge_lengths(p0, tris), _edge_lengths(p1, tris)
    v0, v1, a0, a1 = _volume(p0, tris), _volume(p1, tris), _area(p0, tris), _area(p1, tris)
    es = face_frames(p0, tris)
    inv = np.linalg.pinv(es)
    rows = []
    for t, p in samples:
        w = (t - t0) / (t1 - t0)
        lerp_len = (1 - w) * e0 + w * e1
        dev = np.abs(_edge_lengths(p, tris) - lerp_len) / np.maximum(lerp_len, ZERO_LENGTH)
        det = np.linalg.det(np.einsum("tij,tjk->tik", face_frames(p, tris), inv))
        row = {"time": t, "area_ratio": round(_area(p, tris) / max((1 - w) * a0 + w * a1, ZERO_LENGTH), 6),
               "edge_deviation_mean": round(float(dev.mean()), 6), "edge_deviation_p95": round(float(np.percentile(dev, 95)), 6),
               "inverted_faces": int((det <= 0).sum())}
        if closed:
            row["volume_ratio"] = round(_volume(p, tris) / ((1 - w) * v0 + w * v1), 6) if (1 - w) * v0 + w * v1 else None
        rows.append(row)
    return {"frames": rows}


def _edge_lengths(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    q = p[tris]
    return np.linalg.norm(q[:, [1, 2, 0]] - q[:, [0, 1, 2]], axis=2).reshape(-1)


def _area(p: np.ndarray, tris: np.ndarray) -> float:
    q = p[tris]
    return float(0.5 * np.linalg.norm(np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]), axis=1).sum())


def _volume(p: np.ndarray, tris: np.ndarray) -> float:
    q = p[tris]
    return float(np.einsum("ti,ti->t", q[:, 0], np.cross(q[:, 1], q[:, 2])).sum() / 6.0)


__all__ = ["ArapPath", "arap_samples", "face_deformation", "frames_of", "is_closed", "path_figures", "thin_samples"]
