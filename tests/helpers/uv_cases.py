"""UV-map pairs that break the thesis's assumptions, built in code (numpy and xatlas; no pxr).

Shared by the tests and ``benchmarks/bench_uv.py``. Every case is one mesh with two UV maps
(faceVarying, indexed): ``Case.source`` and ``Case.target``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from usdmorph.mesh import triangulate
from usdmorph.model import UVSet


@dataclass
class Case:
    name: str
    points: np.ndarray
    counts: np.ndarray
    indices: np.ndarray
    source: UVSet
    target: UVSet

    @property
    def tris(self):
        return triangulate(self.counts)


def _uvset(corner_uv: np.ndarray) -> UVSet:
    uniq, inverse = np.unique(np.round(corner_uv, 9), axis=0, return_inverse=True)
    return UVSet("st", uniq.astype(np.float64), inverse.reshape(-1).astype(np.int64), "faceVarying")


def _rot(uv: np.ndarray, deg, centre) -> np.ndarray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    d = uv - centre
    return np.stack([c * d[..., 0] - s * d[..., 1], s * d[..., 0] + c * d[..., 1]], axis=-1) + centre


def grid(nx: int, ny: int, bump: float = 0.15):
    """A bumpy (nx x ny)-quad sheet over [0, 1]²: points, counts, indices, (x, y) per corner."""
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1))
    z = bump * np.sin(3 * xs) * np.cos(2 * ys)
    points = np.stack([xs.ravel(), ys.ravel(), z.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    quads = np.stack([a, a + 1, a + nx + 2, a + nx + 1], axis=1)
    return points, np.full(len(quads), 4), quads.ravel(), points[quads.ravel(), :2]


def two_islands_opposite(n: int = 16, grow_left: float = 1.0) -> Case:
    """Left and right halves are islands in both maps; the target turns the left one +90°
    and the right one -90°: one global angle cannot fit both. ``grow_left`` scales the left
    island in both maps (about its centre)."""
    points, counts, indices, xy = grid(2 * n, n)
    left = np.repeat(xy.reshape(-1, 4, 2).mean(axis=1)[:, 0] < 0.5, 4)
    src = xy * [0.45, 0.9] + [0.05, 0.05]
    src[~left, 0] += 0.05  # a gap: two islands
    tgt = xy.copy()
    tgt[left] = (_rot(xy[left], 90.0, (0.25, 0.5)) - [0.25, 0.5]) * 0.8 + [0.5, 0.27]
    tgt[~left] = (_rot(xy[~left], -90.0, (0.75, 0.5)) - [0.75, 0.5]) * 0.8 + [0.5, 0.73]
    for m in (src, tgt):
        centre = m[left].mean(axis=0)
        m[left] = (m[left] - centre) * grow_left + centre
    return Case("two islands, opposite turns", points, counts, indices, _uvset(src), _uvset(tgt))


def twisted_island(n: int = 24, twist: float = 170.0) -> Case:
    """One island; the target is the source twisted: turned by ``twist`` degrees at its
    centre, falling to none at its rim. Past about 200 degrees a linear blend folds the middle."""
    points, counts, indices, xy = grid(n, n)
    d = xy - 0.5
    r = np.sqrt((d**2).sum(axis=1))
    turn = np.radians(twist) * np.clip(1.0 - r / 0.5, 0.0, 1.0) ** 2
    c, s = np.cos(turn), np.sin(turn)
    tgt = np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]], axis=1) * 0.9 + 0.5
    return Case(f"one island, twisted {twist:g} deg", points, counts, indices, _uvset(xy * 0.9 + 0.05), _uvset(tgt))


def mirrored_island(n: int = 16) -> Case:
    """Two islands; the target mirrors the right one onto the left one (mirrored halves
    sharing texture: the target's islands overlap)."""
    points, counts, indices, xy = grid(2 * n, n)
    right = np.repeat(xy.reshape(-1, 4, 2).mean(axis=1)[:, 0] > 0.5, 4)
    src = xy * [0.45, 0.9] + [0.05, 0.05]
    src[right, 0] += 0.05
    tgt = xy * [0.9, 0.9] + [0.05, 0.05]
    tgt[right, 0] = (1.0 - xy[right, 0]) * 0.9 + 0.05  # x -> 1 - x: onto the left half, mirrored
    return Case("mirrored island", points, counts, indices, _uvset(src), _uvset(tgt))


def sphere(rings: int, segments: int):
    """Unit lat-long sphere of quads (triangles at the poles)."""
    theta = np.linspace(0, np.pi, rings + 2)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    ring_pts = np.stack([np.sin(tt) * np.cos(pp), np.cos(tt), np.sin(tt) * np.sin(pp)], axis=-1).reshape(-1, 3)
    points = np.vstack([[0, 1, 0], ring_pts, [0, -1, 0]])
    north, south = 0, len(points) - 1
    faces = []
    for s in range(segments):
        faces.append([north, 1 + (s + 1) % segments, 1 + s])
    for r in range(rings - 1):
        for s in range(segments):
            a = 1 + r * segments + s
            b = 1 + r * segments + (s + 1) % segments
            faces.append([a, b, b + segments, a + segments])
    last = 1 + (rings - 1) * segments
    for s in range(segments):
        faces.append([last + s, last + (s + 1) % segments, south])
    counts = np.array([len(f) for f in faces])
    return points, counts, np.concatenate(faces)


def cube_projection(points, counts, indices, seed: int = 0) -> np.ndarray:
    """Artist-like UVs: each face goes to the island of its dominant normal axis, projected
    flat onto the other two axes; the six islands are turned at random and laid in a 3x2 grid."""
    rng = np.random.default_rng(seed)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    centre = np.add.reduceat(points[indices], starts) / counts[:, None]
    axis = np.argmax(np.abs(centre), axis=1)
    side = np.sign(centre[np.arange(len(centre)), axis])
    island = axis * 2 + (side > 0)
    face = np.repeat(np.arange(len(counts)), counts)
    p = points[indices]
    uv = np.zeros((len(indices), 2))
    for k in range(6):
        sel = island[face] == k
        a = k // 2
        u, v = [i for i in range(3) if i != a]
        flat = np.stack([p[sel, u], p[sel, v]], axis=1)
        f3 = flat.reshape(-1, 3, 2) if np.all(counts == 3) else None
        if f3 is not None:  # keep every island counter-clockwise
            e1, e2 = f3[:, 1] - f3[:, 0], f3[:, 2] - f3[:, 0]
            if np.sum(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) < 0:
                flat[:, 0] *= -1
        flat = _rot(flat, rng.uniform(0, 360), (0.0, 0.0)) / 2.9 * 0.16 + 0.16
        uv[sel] = flat + [(k % 3) / 3, (k // 3) / 2] + [0.005, 0.09]
    return uv


def xatlas_unwrap(points, counts, indices) -> np.ndarray:
    """Per-corner UVs from xatlas's own charts and packing (an auto-unwrap: other seams)."""
    import xatlas

    tris = triangulate(counts)
    tri_pts = indices[tris.corners]
    _vmap, new_idx, uvs = xatlas.parametrize(points.astype(np.float32), tri_pts.astype(np.uint32))
    corner = np.zeros((len(indices), 2))
    for j in (2, 1, 0):  # a polygon corner shared by fan triangles: the first triangle's value
        corner[tris.corners[:, j]] = uvs[new_idx[:, j]]
    return corner


def differently_cut(rings: int = 20, segments: int = 40) -> Case:
    """A sphere whose source map has six cube-projected islands and whose target map is an
    xatlas auto-unwrap: different seams, different island counts, turned islands."""
    points, counts, indices = sphere(rings, segments)
    tris = triangulate(counts)
    tri_counts = np.full(len(tris.corners), 3)
    tri_indices = indices[tris.corners].ravel()  # triangles: xatlas's charts need not respect quads
    src = cube_projection(points, tri_counts, tri_indices)
    tgt = xatlas_unwrap(points, tri_counts, tri_indices)
    return Case("artist islands vs xatlas unwrap", points, tri_counts, tri_indices, _uvset(src), _uvset(tgt))


def large(n: int = 224) -> Case:
    """About 100k triangles: a sheet of 16 islands, each turned its own way in the target."""
    points, counts, indices, xy = grid(n, n)
    cell = np.floor(np.repeat(xy.reshape(-1, 4, 2).mean(axis=1), 4, axis=0) * 4).clip(0, 3)
    src = (xy - cell / 4) * 0.9 + cell / 4 + 0.0125
    rng = np.random.default_rng(1)
    turns = rng.uniform(-180, 180, 16)
    tgt = np.zeros_like(xy)
    for k in range(16):
        sel = (cell[:, 0] + 4 * cell[:, 1]) == k
        centre = (cell[sel][0] + 0.5) / 4
        tgt[sel] = _rot(src[sel], turns[k], centre)
    return Case("100k triangles, 16 islands turned apart", points, counts, indices, _uvset(src), _uvset(tgt))


CORPUS = {
    "opposite": two_islands_opposite,
    "twisted": twisted_island,
    "twisted_fold": lambda: twisted_island(48, twist=300.0),
    "mirrored": mirrored_island,
    "differently_cut": differently_cut,
    "large": large,
    "differently_cut_100k": lambda: differently_cut(160, 320),
}
