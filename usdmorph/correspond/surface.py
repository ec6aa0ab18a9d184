"""A triangle mesh to query: closest points with their triangle and barycentrics, areas,
normals, and area-weighted samples. The closest-point queries walk a bounding-volume hierarchy
in the kernel room (``_kernels/closest.py``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import by_corner, triangle_edges
from ..tolerances import TINY


@dataclass(frozen=True)
class Hit:
    """Closest points: (q,) distances, (q,) triangles, (q, 3) barycentrics, (q, 3) points."""

    distance: np.ndarray
    tri: np.ndarray
    bary: np.ndarray
    point: np.ndarray


class Surface:
    """``points`` (n, 3) float64 and ``tris`` (t, 3) int64 vertex indices."""

    def __init__(self, points: np.ndarray, tris: np.ndarray):
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.tris = np.ascontiguousarray(tris, dtype=np.int64)
        p = self.points[self.tris]
        cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        twice = np.linalg.norm(cross, axis=1)
        self.areas = 0.5 * twice
        self.normals = cross / np.maximum(twice, TINY)[:, None]
        used = self.points[np.unique(self.tris)] if len(self.tris) else self.points
        self.diagonal = float(np.linalg.norm(used.max(axis=0) - used.min(axis=0))) if len(used) else 0.0
        self._tree = None
        self._rim = None

    @property
    def area(self) -> float:
        return float(self.areas.sum())

    def centroid(self) -> np.ndarray:
        """The area-weighted centroid of the surface."""
        c = self.points[self.tris].mean(axis=1)
        return (c * self.areas[:, None]).sum(axis=0) / max(self.area, TINY)

    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted vertex normals (zero at a vertex no triangle uses)."""
        out = np.zeros_like(self.points)
        weighted = self.normals * self.areas[:, None]
        for k in range(3):
            np.add.at(out, self.tris[:, k], weighted)
        return out / np.maximum(np.linalg.norm(out, axis=1), TINY)[:, None]

    def rim(self) -> np.ndarray:
        """(t, 3) bool: the edge of each triangle opposite corner k is on the boundary (one
        triangle has it: an open mesh's rim)."""
        if self._rim is None:
            e = np.sort(by_corner(triangle_edges(self.tris)[:, [1, 2, 0]]), axis=1)  # opposite corners 0, 1, 2
            _u, inv, counts = np.unique(e, axis=0, return_inverse=True, return_counts=True)
            self._rim = (counts[inv.ravel()] == 1).reshape(3, -1).T.copy()
        return self._rim

    def on_rim(self, hit: Hit) -> np.ndarray:
        """Closest points on the boundary (an open mesh's rim)."""
        rim = self.rim()
        if not rim.any():
            return np.zeros(len(hit.tri), dtype=bool)
        low = np.argmin(hit.bary, axis=1)
        on_edge = hit.bary[np.arange(len(low)), low] < 1e-9
        return on_edge & rim[hit.tri, low]

    def closest(self, queries: np.ndarray) -> Hit:
        """The closest point of the surface to each query (an infinite distance when the surface
        has no triangle)."""
        from .._kernels import closest as kernel

        q = np.ascontiguousarray(queries, dtype=np.float64).reshape(-1, 3)
        if len(q) == 0 or len(self.tris) == 0:
            return Hit(np.full(len(q), np.inf), np.zeros(len(q), np.int64), np.tile([1.0, 0.0, 0.0], (len(q), 1)),
                       q.copy())
        if self._tree is None:
            self._corners = np.ascontiguousarray(self.points[self.tris])
            self._tree = kernel.build(self._corners)
        d2, tri, bary = kernel.query(self._corners, self._tree, q)
        point = np.einsum("qk,qkd->qd", bary, self._corners[tri])
        return Hit(np.sqrt(np.maximum(d2, 0.0)), tri, bary, point)

    def at(self, tri: np.ndarray, bary: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
        """(q, 3) the points at (triangle, barycentrics), on ``points`` (default: this
        surface's own)."""
        pts = self.points if points is None else points
        return np.einsum("qk,qkd->qd", bary, pts[self.tris[tri]])

    def samples(self, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(points (m, 3), weights (m,) summing to 1): every vertex and, on a coarse surface,
        random area-weighted points besides (``count`` in all at least), for distances that
        speak for the whole area."""
        weights = np.zeros(len(self.points))
        for k in range(3):
            np.add.at(weights, self.tris[:, k], self.areas / 3.0)
        used = weights > 0
        pts, w = self.points[used], weights[used]
        extra = count - len(pts)
        if extra > 0 and self.area > 0:
            rng = np.random.default_rng(seed)
            tri = rng.choice(len(self.tris), size=extra, p=self.areas / self.area)
            r1, r2 = np.sqrt(rng.random(extra)), rng.random(extra)
            bary = np.stack([1 - r1, r1 * (1 - r2), r1 * r2], axis=1)
            pts = np.concatenate([pts, self.at(tri, bary)])
            w = np.concatenate([w, np.full(extra, self.area / extra)])  # the vertices' and the samples' halves
            w[: used.sum()] *= 0.5
            w[used.sum():] *= 0.5
        return pts, w / max(w.sum(), TINY)
