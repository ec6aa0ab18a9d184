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

numpy and scipy only; points (n, 3) float64, triangles (t, 3) point indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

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


def face_adjacency(tris: np.ndarray):
    """The triangles' dual graph as a symmetric sparse matrix: (i, j) when they share an edge."""
    from scipy.sparse import coo_matrix

    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    key = np.minimum(e[:, 0], e[:, 1]) * (int(tris.max(initial=0)) + 1) + np.maximum(e[:, 0], e[:, 1])
    face = np.tile(np.arange(len(tris)), 3)
    order = np.argsort(key, kind="stable")
    key, face = key[order], face[order]
    same = np.nonzero(key[1:] == key[:-1])[0]
    a, b = face[same], face[same + 1]
    n = len(tris)
    return coo_matrix((np.ones(2 * len(a)), (np.r_[a, b], np.r_[b, a])), shape=(n, n)).tocsr()


def _consistent_branches(rotvec: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Rotation vectors r + 2 pi k r/|r| (k in -2..2) chosen so that neighbours differ least:
    a breadth-first walk from the least-turned face of each connected piece, each face against
    the face it was reached from (``_walk_branches``)."""
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    angle = np.linalg.norm(rotvec, axis=1)
    axis = np.where(angle[:, None] > ZERO_LENGTH, rotvec / np.maximum(angle, ZERO_LENGTH)[:, None], 0.0)
    out = rotvec.copy()
    graph = face_adjacency(tris)
    count, labels = connected_components(graph, directed=False)
    for piece in range(count):
        members = np.nonzero(labels == piece)[0]
        root = int(members[np.argmin(angle[members])])
        order, parent = breadth_first_order(graph, root, directed=False, return_predecessors=True)
        _walk_branches(order.astype(np.int64), parent.astype(np.int64), rotvec, axis, out)
    return out


@numba.njit(cache=True, nogil=True)
def _walk_branches(order, parent, rotvec, axis, out):
    """In breadth-first order (each face after the face it was reached from): the branch
    r + 2 pi k r/|r|, k in -2..2, nearest its parent's chosen one."""
    for n in range(1, len(order)):
        f, p = order[n], parent[order[n]]
        best, best_d = 0.0, np.inf
        for k in range(-2, 3):
            shift = 2.0 * np.pi * k
            d = 0.0
            for i in range(3):
                diff = rotvec[f, i] + shift * axis[f, i] - out[p, i]
                d += diff * diff
            if d < best_d:
                best, best_d = shift, d
        for i in range(3):
            out[f, i] = rotvec[f, i] + best * axis[f, i]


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
    _face_jacobians(d.rotvec, d.stretch_axes, d.log_sigma, float(t), out)
    return out


@numba.njit(cache=True, nogil=True)
def _scatter_lerped_edges(jac, edges, len0, len1, t, tail, head, weight, out):
    """out[head] += w e and out[tail] -= w e for every face's three edges, where e is the edge
    J e_src given the length on the straight path between the ends' (``len0``, ``len1`` (t, 3)):
    the triangle of those lengths, turned in the plane of the triangle J e_src to fit it best
    (2D Procrustes about the centroids). A face whose J e_src has no plane (or whose lengths
    vanish) keeps J e_src."""
    v = np.empty((3, 3))
    px, py, qx, qy = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    for f in range(len(jac)):
        for k in range(3):
            for i in range(3):
                v[k, i] = jac[f, i, 0] * edges[f, k, 0] + jac[f, i, 1] * edges[f, k, 1] + jac[f, i, 2] * edges[f, k, 2]
        a = (1.0 - t) * len0[f, 0] + t * len1[f, 0]
        b = (1.0 - t) * len0[f, 1] + t * len1[f, 1]
        c = (1.0 - t) * len0[f, 2] + t * len1[f, 2]
        # the plane of J e_src: u along its first edge, w across it (corners 0, v0, v0 + v1)
        q1 = np.sqrt(v[0, 0] ** 2 + v[0, 1] ** 2 + v[0, 2] ** 2)
        s0, s1, s2 = v[0, 0] + v[1, 0], v[0, 1] + v[1, 1], v[0, 2] + v[1, 2]
        nx = v[0, 1] * s2 - v[0, 2] * s1
        ny = v[0, 2] * s0 - v[0, 0] * s2
        nz = v[0, 0] * s1 - v[0, 1] * s0
        nn = np.sqrt(nx * nx + ny * ny + nz * nz)
        if a > 1e-300 and q1 > 1e-300 and nn > 1e-24 * q1 * q1:
            u0, u1, u2 = v[0, 0] / q1, v[0, 1] / q1, v[0, 2] / q1
            n0, n1, n2 = nx / nn, ny / nn, nz / nn
            w0, w1, w2 = n1 * u2 - n2 * u1, n2 * u0 - n0 * u2, n0 * u1 - n1 * u0
            qx[1], qy[1] = q1, 0.0
            qx[2], qy[2] = s0 * u0 + s1 * u1 + s2 * u2, s0 * w0 + s1 * w1 + s2 * w2
            # the triangle of the lengths: corner 1 at (a, 0), |corner 2| = c, |corner 2 - corner 1| = b
            x2 = (a * a + c * c - b * b) / (2.0 * a)
            px[1], py[1] = a, 0.0
            px[2], py[2] = x2, np.sqrt(max(c * c - x2 * x2, 0.0))
            mpx, mpy = (px[1] + px[2]) / 3.0, (py[1] + py[2]) / 3.0
            mqx, mqy = (qx[1] + qx[2]) / 3.0, (qy[1] + qy[2]) / 3.0
            cross, dot = 0.0, 0.0
            for k in range(3):
                cross += (px[k] - mpx) * (qy[k] - mqy) - (py[k] - mpy) * (qx[k] - mqx)
                dot += (px[k] - mpx) * (qx[k] - mqx) + (py[k] - mpy) * (qy[k] - mqy)
            ang = np.arctan2(cross, dot)
            cs, sn = np.cos(ang), np.sin(ang)
            for k in range(3):
                k1 = (k + 1) % 3
                ex, ey = px[k1] - px[k], py[k1] - py[k]
                dx, dy = cs * ex - sn * ey, sn * ex + cs * ey
                v[k, 0] = dx * u0 + dy * w0
                v[k, 1] = dx * u1 + dy * w1
                v[k, 2] = dx * u2 + dy * w2
        for k in range(3):
            m = 3 * f + k
            for i in range(3):
                out[head[m], i] += weight[m] * v[k, i]
                out[tail[m], i] -= weight[m] * v[k, i]


@numba.njit(cache=True, nogil=True, parallel=True)
def _face_jacobians(rotvec, axes, log_sigma, t, out):
    """Per face: R(t) by Rodrigues' formula from t * rotvec, S(t) = V diag(exp(t log sigma)) V^T,
    J = R S; one compiled pass (the frames' hot path)."""
    for f in numba.prange(len(rotvec)):
        x, y, z = t * rotvec[f, 0], t * rotvec[f, 1], t * rotvec[f, 2]
        angle = np.sqrt(x * x + y * y + z * z)
        if angle > 1e-12:
            kx, ky, kz = x / angle, y / angle, z / angle
            c, sn = np.cos(angle), np.sin(angle)
        else:
            kx, ky, kz, c, sn = 0.0, 0.0, 0.0, 1.0, 0.0
        oc = 1.0 - c
        r00, r01, r02 = c + kx * kx * oc, kx * ky * oc - kz * sn, kx * kz * oc + ky * sn
        r10, r11, r12 = ky * kx * oc + kz * sn, c + ky * ky * oc, ky * kz * oc - kx * sn
        r20, r21, r22 = kz * kx * oc - ky * sn, kz * ky * oc + kx * sn, c + kz * kz * oc
        e0, e1, e2 = np.exp(t * log_sigma[f, 0]), np.exp(t * log_sigma[f, 1]), np.exp(t * log_sigma[f, 2])
        for j in range(3):
            # column j of S = sum_k e_k v_k v_k[j]
            s0 = e0 * axes[f, 0, 0] * axes[f, j, 0] + e1 * axes[f, 0, 1] * axes[f, j, 1] + e2 * axes[f, 0, 2] * axes[f, j, 2]
            s1 = e0 * axes[f, 1, 0] * axes[f, j, 0] + e1 * axes[f, 1, 1] * axes[f, j, 1] + e2 * axes[f, 1, 2] * axes[f, j, 2]
            s2 = e0 * axes[f, 2, 0] * axes[f, j, 0] + e1 * axes[f, 2, 1] * axes[f, j, 1] + e2 * axes[f, 2, 2] * axes[f, j, 2]
            out[f, 0, j] = r00 * s0 + r01 * s1 + r02 * s2
            out[f, 1, j] = r10 * s0 + r11 * s1 + r12 * s2
            out[f, 2, j] = r20 * s0 + r21 * s1 + r22 * s2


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
        self.tail = self.tris[:, [0, 1, 2]].reshape(-1)
        self.head = self.tris[:, [1, 2, 0]].reshape(-1)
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

        frames = frames_of(start, end)
        workers = max(1, min(len(frames), threads or os.cpu_count() or 1))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            points = list(pool.map(lambda f: self.at((f - start) / (end - start)), frames))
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
        _scatter_lerped_edges(j, self.edges, self.lengths[0], self.lengths[1], float(t), self.tail, self.head,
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


def is_closed(tris: np.ndarray) -> bool:
    """Every edge is shared by exactly two triangles."""
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    _u, counts = np.unique(e, axis=0, return_counts=True)
    return bool(len(counts)) and bool(np.all(counts == 2))
