"""Packing the shared map's charts into [0, 1]² without overlap (xatlas, numpy, scipy).

Each chart is first scaled about its centroid so that its share of the atlas is its share of
the input maps (blended like the maps themselves), which keeps every chart's texel density
close to its inputs' instead of giving all charts one scale. xatlas's packer then places the
pieces with a padding in texels of the output texture; usdmorph only takes each piece's
placement (a rotation, possibly a reflection, and a translation) from xatlas and applies it in
float64 to the piece's own values, so the shapes are exactly the ones the interpolation made.

xatlas re-lays-out (and distorts) any chart containing a zero-area triangle, so it is only
given triangles with area: a chart whose area-carrying parts meet only through zero-area
triangles is packed as several pieces, each zero-area polygon going with a neighbouring
piece, and a value two pieces share is duplicated (a seam along a triangle of no area, which
no texel can see).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .charts import degenerate_mask
from .model import Triangulation
from .uvmap import signed_areas

#: xatlas packs on a grid of at most this many texels a side; its padding is scaled to match
PACK_RESOLUTION = 2048


def default_padding(size: int) -> int:
    """Texels between charts for a ``size``² texture: 2 at 1K and below, then size / 512, so
    charts stay apart in the mip levels a renderer uses at a distance."""
    return max(2, size // 512)


@dataclass(frozen=True)
class Packing:
    values: np.ndarray  # (k', 2) st in [0, 1]²
    corner_index: np.ndarray  # (c,) value of each face-vertex corner
    padding_texels: float  # the smallest gap the packer was asked for, in output texels
    atlas_texels: tuple[int, int]  # xatlas's atlas size before the uniform fit
    pieces: int  # what xatlas placed
    parked_triangles: int  # triangles of no area with no piece to join, put on one texel
    split_values: int  # values duplicated because two pieces share them


def chart_shares(src_area: np.ndarray, tgt_area: np.ndarray, blend: float) -> np.ndarray:
    """(n,) each chart's wanted share of the packed area: its share of each input map's
    area, blended like the maps."""
    def share(a):
        total = a.sum()
        return a / total if total > 0 else np.zeros_like(a)

    return (1.0 - blend) * share(src_area) + blend * share(tgt_area)


def _pieces(tri_values: np.ndarray, tris: Triangulation, flat: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """Pieces for xatlas: triangles with area joined through shared edges, plus every
    triangle of the same polygon; a polygon of no area joins a piece it shares a value with.
    Returns (count, (t,) piece, (t,) bool parked: no piece to join)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from .arap import triangle_adjacency

    t = len(tri_values)
    indptr, indices = triangle_adjacency(tri_values)
    src = np.repeat(np.arange(t), np.diff(indptr))
    keep = ~flat[src] & ~flat[indices]
    same_face = np.nonzero(tris.face[1:] == tris.face[:-1])[0]
    rows = np.concatenate([src[keep], same_face])
    cols = np.concatenate([indices[keep], same_face + 1])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(t, t))
    _n, comp = connected_components(graph, directed=False)
    solid = np.bincount(comp, weights=~flat, minlength=comp.max(initial=-1) + 1) > 0
    # polygons of no area: take the piece of a neighbour through a shared value, spreading out
    piece = np.where(solid[comp], comp, -1)
    for _ in range(64):
        loose = piece < 0
        if not np.any(loose):
            break
        value_piece = np.full(int(tri_values.max(initial=0)) + 1, -1)
        held = ~loose
        value_piece[tri_values[held].reshape(-1)] = np.repeat(piece[held], 3)
        guess = value_piece[tri_values[loose]].max(axis=1)
        if not np.any(guess >= 0):
            break
        idx = np.nonzero(loose)[0]
        # a whole polygon moves together: the first guess of its triangles
        face_guess = np.full(int(tris.face.max(initial=0)) + 1, -1)
        got = guess >= 0
        face_guess[tris.face[idx[got]]] = guess[got]
        piece[idx] = face_guess[tris.face[idx]]
    parked = piece < 0
    piece = np.where(parked, comp.max(initial=0) + 1, piece)  # one piece for the parked ones
    uniq, piece = np.unique(piece, return_inverse=True)
    return len(uniq), piece.reshape(-1), parked


def _placement(a: np.ndarray, b: np.ndarray, group: np.ndarray, n: int):
    """Per group the similarity (reflection allowed) taking points ``a`` onto ``b``:
    (centre_a (n, 2), centre_b (n, 2), matrix (n, 2, 2) = scale * orthogonal)."""
    cnt = np.maximum(np.bincount(group, minlength=n), 1)
    ca = np.stack([np.bincount(group, weights=a[:, i], minlength=n) for i in (0, 1)], axis=1) / cnt[:, None]
    cb = np.stack([np.bincount(group, weights=b[:, i], minlength=n) for i in (0, 1)], axis=1) / cnt[:, None]
    da, db = a - ca[group], b - cb[group]
    h = np.zeros((n, 2, 2))
    for i in (0, 1):
        for j in (0, 1):
            h[:, i, j] = np.bincount(group, weights=db[:, i] * da[:, j], minlength=n)
    u, s, vt = np.linalg.svd(h)
    rot = np.einsum("nij,njk->nik", u, vt)
    norm = np.bincount(group, weights=(da**2).sum(axis=1), minlength=n)
    scale = np.where(norm > 0, s.sum(axis=1) / np.where(norm > 0, norm, 1.0), np.inf)
    # xatlas gives all charts one scale, up to its rounding to texels; taking the smallest
    # keeps every chart's share exact and every chart inside the place xatlas gave it
    sizeable = norm >= 1e-4 * norm.max(initial=0.0)
    common = float(scale[sizeable].min()) if np.any(sizeable) else 1.0
    return ca, cb, rot * common


def pack(values: np.ndarray, corner_index: np.ndarray, tris: Triangulation, labels: np.ndarray, count: int,
         shares: np.ndarray, size: int, padding: int | None = None) -> Packing:
    """Scale each chart to its share, pack with xatlas, fit into [0, 1]² (module docstring).

    ``values`` (k, 2): every chart laid out in its own frame (they may overlap each other);
    ``corner_index`` (c,): the value of each face-vertex corner; ``labels`` (t,): the chart of
    each triangle of ``tris``.
    """
    import xatlas

    want = default_padding(size) if padding is None else int(padding)
    tri_values = corner_index[tris.corners]
    tri_st = values[tri_values]
    area = np.bincount(labels, weights=np.abs(signed_areas(tri_st)), minlength=count)
    # scale every chart about its centroid to its share
    value_chart = np.zeros(len(values), dtype=np.int64)
    value_chart[tri_values.reshape(-1)] = np.repeat(labels, 3)
    live = (area > 0) & (shares > 0)
    scale = np.where(live, np.sqrt(np.where(live, shares, 0.0) / np.where(area > 0, area, 1.0)), 0.0)
    scale *= math.sqrt(max(int(live.sum()), 1))  # a chart of mean share measures about one unit
    centre = np.stack([np.bincount(value_chart, weights=values[:, i], minlength=count) for i in (0, 1)], axis=1)
    centre /= np.maximum(np.bincount(value_chart, minlength=count), 1)[:, None]
    scaled = (values - centre[value_chart]) * scale[value_chart, None]

    # pieces, and one value per (value, piece)
    flat = degenerate_mask(scaled[tri_values]) | ~live[labels]
    n_pieces, piece, parked = _pieces(tri_values, tris, flat)
    key = tri_values.astype(np.int64) * n_pieces + piece[:, None]
    uniq, new_tri = np.unique(key.reshape(-1), return_inverse=True)
    new_tri = new_tri.reshape(-1, 3)
    new_value = uniq // n_pieces
    new_piece = uniq % n_pieces
    points = scaled[new_value]

    solid = ~flat
    out = np.zeros_like(points)
    atlas_size, gap = (0, 0), 0.0
    if np.any(solid):
        keep_vals, local = np.unique(new_tri[solid], return_inverse=True)
        local = local.reshape(-1, 3).astype(np.uint32)
        uv32 = np.ascontiguousarray(points[keep_vals], dtype=np.float32)
        mats = np.ascontiguousarray(piece[solid].astype(np.uint32).reshape(-1, 1))
        resolution = min(size, PACK_RESOLUTION)
        # xatlas's atlas comes out somewhat larger than ``resolution``: one texel of headroom
        pad = max(1, math.ceil(want * resolution / size)) + 1
        for _attempt in range(4):
            atlas = xatlas.Atlas()
            atlas.add_uv_mesh(uv32, local, mats)
            options = xatlas.PackOptions()
            options.resolution = resolution
            options.padding = pad
            options.bilinear = True
            atlas.generate(xatlas.ChartOptions(), options)
            w, h = int(atlas.width), int(atlas.height)
            gap = pad * size / max(w, h)
            if gap >= want - 1e-9:
                break
            pad = math.ceil(pad * want / gap)
        vmap, index, uv = atlas.get_mesh(0)
        if len(index) != len(local):
            raise RuntimeError(f"xatlas returned {len(index)} of {len(local)} triangles")
        texels = uv.astype(np.float64) * np.array([w, h])
        placed = np.zeros((len(keep_vals), 2))
        placed[vmap.astype(np.int64)] = texels
        # each piece's placement, fitted to what xatlas did and applied to all its values
        group = new_piece[keep_vals]
        ca, cb, m = _placement(points[keep_vals], placed, group, n_pieces)
        p = new_piece
        moved = np.einsum("nij,nj->ni", m[p], points - ca[p]) + cb[p]
        out = moved / max(w, h)
        atlas_size = (w, h)
    # what has no place: the centre of the first texel
    parked_vals = np.zeros(len(points), dtype=bool)
    parked_vals[new_tri[parked].reshape(-1)] = True
    has_solid = np.zeros(n_pieces, dtype=bool)
    has_solid[piece[solid]] = True
    out[~has_solid[new_piece] | parked_vals] = 0.5 / size
    # back to face-vertex corners: every corner's polygon lies in one piece
    corner_piece = np.zeros(len(corner_index), dtype=np.int64)
    corner_piece[tris.corners.reshape(-1)] = np.repeat(piece, 3)
    new_corner = np.searchsorted(uniq, corner_index.astype(np.int64) * n_pieces + corner_piece)
    return Packing(values=out, corner_index=new_corner.astype(np.int64), padding_texels=float(gap),
                   atlas_texels=atlas_size, pieces=int(has_solid.sum()), parked_triangles=int(parked.sum()),
                   split_values=int(len(uniq) - len(np.unique(new_value))))
