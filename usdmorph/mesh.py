"""Polygon triangulation and topology checks (numpy only)."""

from __future__ import annotations

import numpy as np

from .errors import InputError, TopologyMismatchError, quote_path
from .model import MeshData, Triangulation
from .tolerances import COLLAPSED_UV_AREA, MAP_EXTENT_FLOOR


def triangulate(face_counts: np.ndarray) -> Triangulation:
    """Fan-triangulate polygons given by their vertex counts.

    Face f with corners c0..c(n-1) (in faceVertexIndices order) becomes triangles
    (c0, ci, ci+1) for i = 1..n-2, so winding and the first corner are kept.
    """
    counts = np.asarray(face_counts, dtype=np.int64)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1])) if len(counts) else np.zeros(0, np.int64)
    per_face = np.maximum(counts - 2, 0)
    face = np.repeat(np.arange(len(counts), dtype=np.int64), per_face)
    # i-th triangle within its face: 0 .. n-3
    first_tri = np.concatenate(([0], np.cumsum(per_face)[:-1])) if len(counts) else per_face
    local = np.arange(len(face), dtype=np.int64) - np.repeat(first_tri, per_face)
    base = starts[face]
    corners = np.stack([base, base + local + 1, base + local + 2], axis=1)
    return Triangulation(corners=corners, face=face)


def check_same_topology(source: MeshData, target: MeshData) -> None:
    """Raise ``TopologyMismatchError`` naming both counts and the first differing face."""
    where = f"{quote_path(source.layer)} <{source.prim_path}> and {quote_path(target.layer)} <{target.prim_path}>"
    fix = "the morph needs two meshes with one vertex order and face list (e.g. one exported from the other)."
    ns, nt = len(source.points), len(target.points)
    fs, ft = len(source.face_counts), len(target.face_counts)
    if ns != nt or fs != ft:
        raise TopologyMismatchError(
            f"{where} differ in topology: source has {ns} points and {fs} faces, "
            f"target has {nt} points and {ft} faces; {fix}"
        )
    bad = np.nonzero(source.face_counts != target.face_counts)[0]
    if len(bad) == 0 and not np.array_equal(source.face_indices, target.face_indices):
        starts = np.concatenate(([0], np.cumsum(source.face_counts)[:-1]))
        corner = int(np.nonzero(source.face_indices != target.face_indices)[0][0])
        bad = np.array([np.searchsorted(starts, corner, side="right") - 1])
    if len(bad):
        f = int(bad[0])
        s0 = int(np.sum(source.face_counts[:f]))
        sv = source.face_indices[s0 : s0 + source.face_counts[f]].tolist()
        tv = target.face_indices[s0 : s0 + target.face_counts[f]].tolist() if source.face_counts[f] == target.face_counts[f] else "(a face of %d vertices)" % target.face_counts[f]
        raise TopologyMismatchError(
            f"{where} differ in topology: face {f} is {sv} in the source and {tv} in the target "
            f"({fs} faces each); {fix}"
        )


def check_mesh(mesh: MeshData) -> None:
    """Validate counts, indices and finite values ourselves (USD's validators do not)."""
    where = f"{quote_path(mesh.layer)} <{mesh.prim_path}>"
    counts, idx, pts = mesh.face_counts, mesh.face_indices, mesh.points
    if len(pts) == 0 or len(counts) == 0:
        raise InputError(f"mesh {where} is empty ({len(pts)} points, {len(counts)} faces); pick a mesh with geometry.")
    if np.any(counts < 3):
        f = int(np.nonzero(counts < 3)[0][0])
        raise InputError(f"mesh {where} has face {f} with {int(counts[f])} vertices; faces need 3 or more. Fix the mesh's faceVertexCounts.")
    if int(counts.sum()) != len(idx):
        raise InputError(
            f"mesh {where} has faceVertexCounts summing to {int(counts.sum())} but {len(idx)} faceVertexIndices; fix the mesh."
        )
    if len(idx) and (idx.min() < 0 or idx.max() >= len(pts)):
        k = int(np.nonzero((idx < 0) | (idx >= len(pts)))[0][0])
        raise InputError(
            f"mesh {where} faceVertexIndices[{k}] = {int(idx[k])} is outside [0, {len(pts)}); fix the mesh."
        )
    if not np.all(np.isfinite(pts)):
        k = int(np.nonzero(~np.all(np.isfinite(pts), axis=1))[0][0])
        raise InputError(f"mesh {where} point {k} is not finite ({pts[k].tolist()}); fix the points.")
    uv = mesh.uv
    if not np.all(np.isfinite(uv.values)):
        k = int(np.nonzero(~np.all(np.isfinite(uv.values), axis=1))[0][0])
        raise InputError(f"mesh {where} primvars:{uv.name} value {k} is not finite; fix the UVs.")
    check_uv_area(mesh, where)


#: fail when more than this share of the surface has UV triangles of no area
MAX_COLLAPSED_SURFACE = 0.5


def check_uv_area(mesh: MeshData, where: str) -> None:
    """Refuse a UV map that collapses most of the surface to nothing (all UVs equal, say):
    no texel would be left to carry its texture. Some zero-area UV triangles are common
    (slivers along seams) and are merely skipped by the warp."""
    tris = triangulate(mesh.face_counts).corners
    p = mesh.points[mesh.face_indices[tris]]
    area3d = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    st = mesh.uv.corners()[tris]
    a = st[:, 1] - st[:, 0]
    b = st[:, 2] - st[:, 0]
    area_uv = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    scale = max(float(np.abs(st).max()) if st.size else 1.0, MAP_EXTENT_FLOOR)
    collapsed = area_uv <= COLLAPSED_UV_AREA * scale * scale
    total = float(area3d.sum())
    share = float(area3d[collapsed].sum()) / total if total > 0 else float(collapsed.mean() if len(collapsed) else 0)
    if share > MAX_COLLAPSED_SURFACE:
        raise InputError(f"mesh {where} primvars:{mesh.uv.name} gives {share:.0%} of the surface no UV area "
                         "(collapsed UVs); unwrap the mesh or pass another --uv-primvar.")


def convert_frame(points: np.ndarray, from_up: str, from_mpu: float, to_up: str, to_mpu: float) -> tuple[np.ndarray, str]:
    """Express points authored in (from_up, from_mpu) in the frame (to_up, to_mpu)."""
    out = np.asarray(points, dtype=np.float64)
    notes = []
    if from_mpu != to_mpu:
        out = out * (from_mpu / to_mpu)
        notes.append(f"scaled by {from_mpu / to_mpu:g} (metersPerUnit {from_mpu:g} -> {to_mpu:g})")
    if from_up != to_up:
        x, y, z = out[:, 0], out[:, 1], out[:, 2]
        if from_up == "Y" and to_up == "Z":  # +90 degrees about X: +Y becomes +Z
            out = np.stack([x, -z, y], axis=1)
        else:  # Z-up -> Y-up: -90 degrees about X
            out = np.stack([x, z, -y], axis=1)
        notes.append(f"rotated {from_up}-up -> {to_up}-up about X")
    return out, "; ".join(notes)


# --- a triangle mesh's edges and adjacency (every room asks here) ---------------------------------

def triangle_edges(tris: np.ndarray) -> np.ndarray:
    """(t, 3, 2): edge k of triangle f runs from its corner k to corner k + 1 (mod 3), so
    ``[:, 0]`` are the edges 0 -> 1, ``[:, 1]`` 1 -> 2, ``[:, 2]`` 2 -> 0 (the edge opposite corner
    2, 0 and 1). ``reshape(-1, 2)`` lists them triangle by triangle; ``by_corner`` corner by corner."""
    tris = np.asarray(tris)
    return np.stack([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]], axis=1)


def by_corner(edges: np.ndarray) -> np.ndarray:
    """(3t, 2) the (t, 3, 2) ``triangle_edges`` as all edges 0 -> 1, then all 1 -> 2, then 2 -> 0
    (edge e of the list belongs to triangle e mod t)."""
    return np.ascontiguousarray(np.swapaxes(edges, 0, 1)).reshape(-1, 2)


def undirected_keys(edges: np.ndarray) -> np.ndarray:
    """(m,) int64 one key per undirected edge of ``edges`` (m, 2) vertex pairs (equal for (a, b)
    and (b, a))."""
    e = np.asarray(edges, dtype=np.int64)
    span = int(e.max(initial=0)) + 1
    return np.minimum(e[:, 0], e[:, 1]) * span + np.maximum(e[:, 0], e[:, 1])


def boundary_edges(tris: np.ndarray) -> np.ndarray:
    """(m, 2) the edges (as ``by_corner`` lists them) used by exactly one triangle."""
    e = by_corner(triangle_edges(tris)).astype(np.int64)
    _u, inverse, counts = np.unique(undirected_keys(e), return_inverse=True, return_counts=True)
    return e[counts[inverse] == 1]


def is_closed(tris: np.ndarray) -> bool:
    """Every edge is shared by exactly two triangles."""
    _u, counts = np.unique(undirected_keys(by_corner(triangle_edges(tris))), return_counts=True)
    return bool(len(counts)) and bool(np.all(counts == 2))


def triangle_adjacency(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR (indptr, indices) int64 of the triangles' dual graph: i and j are neighbours when
    they share an edge (consecutive triangles around a non-manifold edge)."""
    from scipy.sparse import coo_matrix

    t = len(tris)
    key = undirected_keys(by_corner(triangle_edges(tris)))
    owner = np.tile(np.arange(t), 3)
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    same = np.nonzero(key[1:] == key[:-1])[0]
    a, b = owner[same], owner[same + 1]
    graph = coo_matrix((np.ones(2 * len(a), dtype=np.int8), (np.r_[a, b], np.r_[b, a])), shape=(t, t)).tocsr()
    return graph.indptr.astype(np.int64), graph.indices.astype(np.int64)
