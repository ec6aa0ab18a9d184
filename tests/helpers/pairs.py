"""Pairs of meshes of different topology with an exact correspondence, for the surface tests.

Both meshes tessellate one smooth closed surface ``blob(u)`` of the unit sphere's directions
u, differently: the source a latitude-longitude sphere (its UVs the longitude and latitude,
one seam), the target a subdivided icosahedron (its UVs six cube-face charts, so its seams
cross the source's triangles). The target is then bent (``bend``) and posed (a similarity).
The true place of source vertex u on the target is ``pose(bend(blob(u)))``; both textures
paint one colour field of u (``fidelity.surface_colour``), so the truth holds for texels too.
"""

from __future__ import annotations

import numpy as np

from usdmorph.mesh import triangulate
from usdmorph.model import UVSet

from .builders import write_mesh_layer, write_texture
from .fidelity import paint
from .shapes import rotation


def latlong(rings: int, segments: int):
    """(unit points (n, 3), triangles (t, 3), faceVarying st (t*3, 2)): poles at +-z, the seam at
    longitude 0 duplicated in st."""
    theta = np.linspace(0.0, np.pi, rings + 1)
    phi = np.linspace(0.0, 2 * np.pi, segments + 1)
    pts = [[0.0, 0.0, 1.0]]
    for t in theta[1:-1]:
        for p in phi[:-1]:
            pts.append([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])
    pts.append([0.0, 0.0, -1.0])
    pts = np.array(pts)
    tris, st = [], []

    def ring(i, j):  # vertex of ring i (1..rings-1), segment j
        return 1 + (i - 1) * segments + j % segments

    last = len(pts) - 1
    for i in range(rings):
        for j in range(segments):
            s0, s1 = j / segments, (j + 1) / segments
            v0, v1 = 1 - i / rings, 1 - (i + 1) / rings
            if i == 0:
                tris.append([0, ring(1, j), ring(1, j + 1)])
                st += [[(s0 + s1) / 2, 1.0], [s0, v1], [s1, v1]]
            elif i == rings - 1:
                tris.append([ring(i, j), last, ring(i, j + 1)])
                st += [[s0, v0], [(s0 + s1) / 2, 0.0], [s1, v0]]
            else:
                a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
                tris += [[a, c, b], [b, c, d]]
                st += [[s0, v0], [s0, v1], [s1, v0], [s1, v0], [s0, v1], [s1, v1]]
    return pts, np.array(tris, dtype=np.int64), np.array(st) * 0.96 + 0.02


def icosphere(levels: int):
    """(unit points, triangles) of an icosahedron subdivided ``levels`` times."""
    g = (1 + 5 ** 0.5) / 2
    v = [[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0], [0, -1, g], [0, 1, g], [0, -1, -g], [0, 1, -g],
         [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]]
    pts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    faces = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
             [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
             [8, 6, 7], [9, 8, 1]]
    for _ in range(levels):
        cache, out = {}, []

        def mid(a, b, cache=cache):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = pts[a] + pts[b]
                pts.append(p / np.linalg.norm(p))
                cache[key] = len(pts) - 1
            return cache[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = out
    return np.array(pts), np.array(faces, dtype=np.int64)


def cube_uvs(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """faceVarying st (t*3, 2): each triangle in the cube-face chart of its centroid's
    dominant axis, the six charts in a 3 x 2 grid."""
    c = points[tris].mean(axis=1)
    axis = np.argmax(np.abs(c), axis=1)
    side = c[np.arange(len(c)), axis] < 0
    chart = axis * 2 + side
    p = points[tris]  # (t, 3, 3)
    u_ax, v_ax = np.array([1, 2, 0])[axis], np.array([2, 0, 1])[axis]
    t_idx = np.arange(len(tris))[:, None]
    u = p[t_idx, np.arange(3)[None, :], u_ax[:, None]] / np.abs(p[t_idx, np.arange(3)[None, :], axis[:, None]])
    v = p[t_idx, np.arange(3)[None, :], v_ax[:, None]] / np.abs(p[t_idx, np.arange(3)[None, :], axis[:, None]])
    u = np.where(side[:, None], -u, u)  # keep each chart's orientation
    col, row = chart % 3, chart // 3
    s = (col[:, None] + 0.5 + 0.42 * np.clip(u, -1.05, 1.05) / 1.05) / 3.0
    t = (row[:, None] + 0.5 + 0.42 * np.clip(v, -1.05, 1.05) / 1.05) / 2.0
    return np.stack([s, t], axis=2).reshape(-1, 2)


def blob(u: np.ndarray) -> np.ndarray:
    """An asymmetric closed surface over the sphere's directions (no rotational symmetry, so
    its pose is found without help)."""
    x, y, z = u[:, 0], u[:, 1], u[:, 2]
    r = 1 + 0.25 * x * y + 0.2 * np.maximum(z, 0) ** 3 + 0.15 * x + 0.1 * np.sin(3 * y)
    return u * r[:, None] * np.array([1.6, 1.0, 0.8])


def bend(p: np.ndarray, amount: float) -> np.ndarray:
    """A smooth deformation (no face inverts for |amount| up to about 0.3)."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return np.stack([x, y + amount * x ** 2, z + 0.5 * amount * np.sin(x)], axis=1)


def posed(p: np.ndarray, degrees: float = 130.0, scale: float = 2.5, move=(3.0, -1.0, 4.0)) -> np.ndarray:
    return scale * p @ rotation([1.0, 2.0, 0.5], degrees).T + np.asarray(move)


def pair_meshes(rings: int = 30, levels: int = 4, amount: float = 0.0, degrees: float = 130.0, scale: float = 2.5,
                move=(3.0, -1.0, 4.0)):
    """(source (unit, points, tris, st), target (unit, points, tris, st), truth (n, 3))."""
    su, s_tris, s_st = latlong(rings, 2 * rings)
    tu, t_tris = icosphere(levels)
    t_st = cube_uvs(tu, t_tris)
    source = (su, blob(su), s_tris, s_st)
    target = (tu, posed(bend(blob(tu), amount), degrees, scale, move), t_tris, t_st)
    return source, target, posed(bend(blob(su), amount), degrees, scale, move)


def _texture(path: str, unit: np.ndarray, tris: np.ndarray, st: np.ndarray, size: int) -> str:
    counts = np.full(len(tris), 3)
    uv = UVSet("st", st, np.arange(len(st)), "faceVarying")
    return write_texture(path, paint(uv, triangulate(counts), unit, tris.reshape(-1), size))


def write_pair(folder: str, size: int = 256, **shape):
    """Both layers with their painted textures: (source path, target path, truth, source, target)."""
    source, target, truth = pair_meshes(**shape)
    paths = []
    for name, (unit, points, tris, st) in (("source", source), ("target", target)):
        tex = _texture(f"{folder}/{name}.png", unit, tris, st, size)
        paths.append(write_mesh_layer(f"{folder}/{name}.usda", points, np.full(len(tris), 3), tris.reshape(-1), st,
                                      None, "faceVarying", tex))
    return paths[0], paths[1], truth, source, target
