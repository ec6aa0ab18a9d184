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
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..model import Triangulation
from ..tolerances import PACKING_GAP, PACKING_THICKNESS, SIZEABLE_PIECE
from ..triangles import degenerate_mask, signed_areas

#: xatlas packs on a grid of at most this many texels a side; its padding is scaled to match
PACK_RESOLUTION = 2048
#: xatlas's atlas grows in steps: one up to this much wider than the resolution is kept
ATLAS_SLACK = 1.03


def default_padding(size: int) -> int:
    """Texels between charts for a ``size``² texture: 4 up to 1K, then size / 256 (8 at 2K, 16
    at 4K), so that, with each chart's colours dilated halfway into the gutter, MIP levels 0-2
    (0-3 at 2K and up) average a chart's border with that chart's own colours."""
    return max(4, size // 256)


@dataclass(frozen=True)
class Packing:
    values: np.ndarray  # (k', 2) st in [0, 1]²
    corner_index: np.ndarray  # (c,) value of each face-vertex corner
    padding_texels: float  # the smallest gap the packer was asked for, in output texels
    atlas_texels: tuple[int, int]  # xatlas's atlas size before the uniform fit
    pieces: int  # what xatlas placed
    boxed_pieces: int  # pieces xatlas would not keep whole (they fold or cross themselves), packed as boxes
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

    from ..mesh import triangle_adjacency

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


def _anchor_flat(points: np.ndarray, tri: np.ndarray, solid: np.ndarray, value_piece: np.ndarray | None = None) -> None:
    """A value only triangles of no area use follows a corner of its triangle that a triangle
    with area uses (in place): a sliver reaching from one piece to where another piece was
    before packing would otherwise cross whatever lies there now."""
    anchored = np.zeros(len(points), dtype=bool)
    anchored[tri[solid].reshape(-1)] = True
    flat_tri = tri[~solid]
    for _ in range(16):
        a = anchored[flat_tri]
        todo = a.any(axis=1) & ~a.all(axis=1)
        if not np.any(todo):
            break
        rows = flat_tri[todo]
        first = rows[np.arange(len(rows)), np.argmax(anchored[rows], axis=1)]
        for j in range(3):
            loose = ~anchored[rows[:, j]]
            points[rows[loose, j]] = points[first[loose]]
        anchored[rows.reshape(-1)] = True
    if value_piece is not None and not anchored.all():
        # what is left (long chains of slivers): onto some value of its piece that has area
        ref = np.full(int(value_piece.max(initial=0)) + 1, -1)
        ref[value_piece[anchored]] = np.nonzero(anchored)[0]
        loose = np.nonzero(~anchored & (ref[value_piece] >= 0))[0]
        points[loose] = points[ref[value_piece[loose]]]


def _placement(a: np.ndarray, b: np.ndarray, group: np.ndarray, n: int):
    """Per group the similarity (reflection allowed) taking points ``a`` onto ``b``:
    (centre_a (n, 2), centre_b (n, 2), matrix (n, 2, 2) = common scale * orthogonal, the same
    with each group's own scale)."""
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
    sizeable = norm >= SIZEABLE_PIECE * norm.max(initial=0.0)
    common = float(scale[sizeable].min()) if np.any(sizeable) else 1.0
    return ca, cb, rot * common, rot * np.where(np.isfinite(scale), scale, 1.0)[:, None, None]


def _proxies(own, boxed: np.ndarray, n_pieces: int):  # noqa: ARG001 - kept for the callers
    """What xatlas is given: each piece's own triangles, or for pieces in ``boxed`` the
    rectangle around them along their principal axes (at least 2 % as thick as long, so
    xatlas never drops it as flat). Returns (points (p, 2), triangles (q, 3), triangle piece
    (q,), point piece (p,))."""
    pts, tri, tri_piece, pt_piece = own
    keep = ~boxed[tri_piece]
    used, local = np.unique(tri[keep], return_inverse=True)
    out_pts, out_tri = [pts[used]], [local.reshape(-1, 3)]
    out_tri_piece, out_pt_piece = [tri_piece[keep]], [pt_piece[used]]
    base = len(used)
    for k in np.nonzero(boxed)[0]:
        mine = pts[pt_piece == k]
        centre = mine.mean(axis=0)
        _u, _s, axes = np.linalg.svd(mine - centre, full_matrices=False)
        local_xy = (mine - centre) @ axes.T
        lo, hi = local_xy.min(axis=0), local_xy.max(axis=0)
        thick = 0.02 * float(max(hi - lo)) + PACKING_THICKNESS
        mid = (lo + hi) / 2
        half = np.maximum((hi - lo) / 2, thick / 2)
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half + mid
        out_pts.append(corners @ axes + centre)
        out_tri.append(np.array([[0, 1, 2], [0, 2, 3]]) + base)
        out_tri_piece.append(np.full(2, k))
        out_pt_piece.append(np.full(4, k))
        base += 4
    return (np.concatenate(out_pts), np.concatenate(out_tri), np.concatenate(out_tri_piece),
            np.concatenate(out_pt_piece))


#: an atlas is destroyed only this long after it was made (``_retire``)
RETIRE_AFTER_S = 0.5
#: ... or this long, once two newer ones exist
RETIRE_SETTLED_S = 0.05
_retired: list = []  # (when made, atlas) not yet destroyed
_retiring = threading.Lock()  # two morphs may pack at once (a TD's threads)


def _retire(atlas=None) -> None:
    """Keep ``atlas`` alive a while, and destroy those kept longer than ``RETIRE_AFTER_S``.

    xatlas's task scheduler wakes its worker threads for shutdown without holding their mutex
    (``~TaskScheduler``: ``wakeup = true; cv.notify_one(); join()``), so a worker that has just
    finished ``generate``'s last task and is about to wait can miss the wake-up and wait for
    ever, and the destructor's ``join`` with it, holding the GIL: the whole process hangs (seen
    once in the suite, on a loaded machine, with the atlas destroyed milliseconds after its
    ``generate``). Destroyed half a second later, its workers are long asleep and the wake-up
    reaches them."""
    now = time.monotonic()
    going = []
    with _retiring:
        if atlas is not None:
            _retired.append((now, atlas))
        # the oldest go first; one behind the two newest goes after a short settling time too, so
        # a packing of many quick runs keeps few schedulers (each with a thread per core) alive
        while _retired and (now - _retired[0][0] >= RETIRE_AFTER_S
                            or (len(_retired) > 2 and now - _retired[0][0] >= RETIRE_SETTLED_S)):
            going.append(_retired.pop(0))
    del going  # destroyed here, outside the lock


def release() -> None:
    """Destroy every atlas kept (``_retire``), once the youngest has settled: the end of a run,
    so a library caller gets back no xatlas worker threads."""
    with _retiring:
        kept = list(_retired)
        _retired.clear()
    if kept:
        wait = RETIRE_AFTER_S - (time.monotonic() - kept[-1][0])
        if wait > 0:
            time.sleep(wait)
    del kept


def _run_xatlas(uv32, idx, mats, tpu: float, res: int, pad: int):
    import xatlas

    _retire()
    atlas = xatlas.Atlas()
    atlas.add_uv_mesh(uv32, idx, mats)
    options = xatlas.PackOptions()
    options.resolution = res
    options.padding = pad
    options.bilinear = True
    options.texels_per_unit = tpu
    atlas.generate(xatlas.ChartOptions(), options)
    _retire(atlas)  # this function's caller drops it: it is destroyed later (``_retire``)
    return atlas


def _xatlas(pts: np.ndarray, tri: np.ndarray, tri_piece: np.ndarray, size: int, want: int, tiles: int = 0):
    """Pack with xatlas: (placed points in atlas texels (p, 2), (w, h), padding in output
    texels). One atlas that grows as needed (resolution 0), at a scale that makes it about
    ``resolution`` texels wide, so the unit square is used whole and no chart is shrunk.

    With ``tiles`` (UDIM output), xatlas packs fixed atlases of ``resolution``² instead, one per
    tile, at the largest scale that needs no more than ``tiles`` of them; atlas a is placed at
    UDIM tile 1001 + a (a % 10 columns, a // 10 rows), so no chart crosses a tile's edge."""
    uv32 = np.ascontiguousarray(pts, dtype=np.float32)
    idx = np.ascontiguousarray(tri, dtype=np.uint32)
    mats = np.ascontiguousarray(tri_piece.astype(np.uint32).reshape(-1, 1))
    resolution = min(size, PACK_RESOLUTION)
    # the gap for the largest atlas kept (3 % over the resolution): one xatlas run, not a second
    # one for a gap a fraction of a texel short (each run costs 0.7 s at 100k faces)
    pad = max(1, math.ceil(want * ATLAS_SLACK * resolution / size))
    area = float(np.abs(signed_areas(pts[tri])).sum())
    if tiles:
        return _xatlas_tiles(uv32, idx, mats, area, resolution, pad, size, tiles)

    # a first scale from the charts' area at a typical packing efficiency, then corrected once
    # or twice from the atlas xatlas made (each run costs about a quarter second at 100k faces);
    # one piece alone (a single-island map) fills the atlas along its longest side, which is
    # exact where the area's guess is a second run (a lat-long sphere's rectangle packs at 1.0)
    tpu = resolution * math.sqrt(0.6 / area) if area > 0 else 1.0
    if len(tri_piece) and int(tri_piece.max()) == int(tri_piece.min()):
        extent = _boxed_extent(np.asarray(pts, dtype=np.float64)[np.unique(tri)])
        if extent > 0:
            tpu = (resolution - 2 * pad - 2) / extent
    for _attempt in range(8):
        atlas = _run_xatlas(uv32, idx, mats, tpu, 0, pad)
        w, h = int(atlas.width), int(atlas.height)
        # xatlas's atlas grows in steps, not in proportion: within 85-103 % of the size is kept
        if max(w, h) > ATLAS_SLACK * resolution or max(w, h) < 0.85 * resolution:
            tpu *= 0.99 * resolution / max(w, h)
        elif pad * size / max(w, h) < want - PACKING_GAP:
            pad += 1
        else:
            break
    vmap, index, uv = atlas.get_mesh(0)
    if atlas.atlas_count != 1 or len(index) != len(idx):
        raise RuntimeError(f"xatlas returned {len(index)} of {len(idx)} triangles in {atlas.atlas_count} atlases")
    placed = np.zeros((len(pts), 2))
    placed[vmap.astype(np.int64)] = uv.astype(np.float64) * np.array([w, h])
    return placed, (w, h), pad * size / max(w, h)


#: points looked at for one piece's rectangle (``_boxed_extent``)
BOX_POINTS = 4096


def _boxed_extent(points: np.ndarray) -> float:
    """The longer side of the least-area rectangle around ``points`` (n, 2), the way xatlas
    turns a chart before placing it (to its convex hull's axis); 0 when they span no area.
    Found over the turns of a quarter circle, by degrees and then by fiftieths of one around
    the best, on at most ``BOX_POINTS`` of the points (a first guess for xatlas's scale, which
    is checked on its atlas: a dense chart's extremes are within a triangle of them; no hull,
    as scipy.spatial alone costs 0.15 s to import)."""
    step = max(1, len(points) // BOX_POINTS)
    pts = points[::step] - points.mean(axis=0) if len(points) else points

    def sides(angles):
        c, s = np.cos(angles), np.sin(angles)
        along, across = pts @ np.stack([c, s]), pts @ np.stack([-s, c])
        return np.stack([np.ptp(along, axis=0), np.ptp(across, axis=0)], axis=1)

    if len(pts) < 3:
        return 0.0
    coarse = np.radians(np.arange(0.0, 90.0, 1.0))
    best = coarse[np.argmin(np.prod(sides(coarse), axis=1))]
    fine = best + np.radians(np.arange(-1.0, 1.0, 0.02))
    box = sides(fine)
    area = np.prod(box, axis=1)
    k = int(np.argmin(area))
    return float(box[k].max()) if area[k] > 0 else 0.0


#: xatlas runs spent looking for the largest scale that fits the UDIM tiles
TILE_SEARCH_RUNS = 10


def _longest_piece(pts: np.ndarray, tri: np.ndarray, tri_piece: np.ndarray) -> float:
    """The largest side of any piece's bounding box along the piece's principal axes (how
    xatlas turns a chart before placing it), in the units of ``pts``."""
    n = int(tri_piece.max(initial=0)) + 1
    piece = np.repeat(tri_piece, 3)
    p = pts[tri.reshape(-1)]
    cnt = np.maximum(np.bincount(piece, minlength=n), 1)
    mean = np.stack([np.bincount(piece, weights=p[:, i], minlength=n) for i in (0, 1)], axis=1) / cnt[:, None]
    d = p - mean[piece]
    sxx, syy, sxy = (np.bincount(piece, weights=w, minlength=n) for w in (d[:, 0] ** 2, d[:, 1] ** 2, d[:, 0] * d[:, 1]))
    angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)  # the principal axis of each piece
    c, s = np.cos(angle)[piece], np.sin(angle)[piece]
    along = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    lo = np.full((n, 2), np.inf)
    hi = np.full((n, 2), -np.inf)
    np.minimum.at(lo, piece, along)
    np.maximum.at(hi, piece, along)
    return float(np.max(hi - lo, initial=0.0))


def _xatlas_tiles(uv32, idx, mats, area: float, res: int, pad: int, size: int, tiles: int):
    """Fixed ``res``² atlases, at most ``tiles`` of them, at the largest scale found by
    bisection (``_xatlas``). The scale never exceeds the one at which the largest piece's
    bounding box fills a tile: xatlas would shrink that piece alone to fit."""
    extent = _longest_piece(uv32.astype(np.float64), idx, mats.reshape(-1))
    lo, hi = 0.0, (res - 2 * pad - 2) / extent if extent > 0 else math.inf
    tpu = min(res * math.sqrt(0.6 * tiles / area) if area > 0 else 1.0, hi)
    fits = None  # the atlas of the largest scale that needed no more than ``tiles`` atlases
    for _run in range(TILE_SEARCH_RUNS):
        atlas = _run_xatlas(uv32, idx, mats, tpu, res, pad)
        if atlas.atlas_count <= tiles:
            lo, fits = tpu, atlas
        else:
            hi = tpu
        if fits is not None and hi <= 1.03 * lo:
            break
        tpu = math.sqrt(lo * hi) if lo > 0 and math.isfinite(hi) else tpu * (1.3 if lo > 0 else 0.7)
    while fits is None:  # still too many tiles: shrink until it fits
        tpu *= 0.7
        atlas = _run_xatlas(uv32, idx, mats, tpu, res, pad)
        fits = atlas if atlas.atlas_count <= tiles else None
    atlas = fits
    vmap, index, uv = atlas.get_mesh(0)
    which, _chart = atlas.get_mesh_vertex_assignment(0)
    if len(index) != len(idx) or atlas.atlas_count > min(tiles, 100):
        raise RuntimeError(f"xatlas returned {len(index)} of {len(idx)} triangles in {atlas.atlas_count} atlases")
    which = which.astype(np.int64)
    corner = np.stack([which % 10, which // 10], axis=1).astype(np.float64)
    placed = np.zeros((len(uv32), 2))
    placed[vmap.astype(np.int64)] = (uv.astype(np.float64) + corner) * res
    return placed, (res, res), pad * size / res


def pack(values: np.ndarray, corner_index: np.ndarray, tris: Triangulation, labels: np.ndarray, count: int,
         shares: np.ndarray, size: int, padding: int | None = None, tiles: int = 0) -> Packing:
    """Scale each chart to its share, pack with xatlas, fit into [0, 1]² (module docstring),
    or with ``tiles`` into UDIM tiles 1001.. of ``size``² texels each, no chart crossing a
    tile's edge (st in [u, u + 1] x [v, v + 1] for tile 1001 + u + 10 v).

    ``values`` (k, 2): every chart laid out in its own frame (they may overlap each other);
    ``corner_index`` (c,): the value of each face-vertex corner; ``labels`` (t,): the chart of
    each triangle of ``tris``.
    """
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
    points = scaled[new_value].copy()
    solid = ~flat
    _anchor_flat(points, new_tri, solid, new_piece)

    out = np.zeros_like(points)
    atlas_size, gap, hulls = (0, 0), 0.0, 0
    if np.any(solid):
        keep_vals, local = np.unique(new_tri[solid], return_inverse=True)
        local = local.reshape(-1, 3)
        own = (points[keep_vals], local, piece[solid], new_piece[keep_vals])
        hull = np.zeros(n_pieces, dtype=bool)
        for _pass in range(3):
            proxy = _proxies(own, hull, n_pieces)
            placed, (w, h), gap = _xatlas(proxy[0], proxy[1], proxy[2], size, want, tiles)
            ca, cb, m, own_m = _placement(proxy[0], placed, proxy[3], n_pieces)
            g = proxy[3]
            fitted = np.einsum("nij,nj->ni", own_m[g], proxy[0] - ca[g]) + cb[g]
            extent = np.linalg.norm(placed - cb[g], axis=1)
            # rigid, up to xatlas's float32 and texel rounding
            off = np.linalg.norm(fitted - placed, axis=1) > 1.0 + 0.01 * extent
            miss = np.bincount(g, weights=off, minlength=n_pieces) > 0
            if not np.any(miss & ~hull):
                break
            # xatlas cut or re-laid-out these pieces (they fold or cross themselves): pack their boxes
            hull |= miss
        if np.any(miss):
            raise RuntimeError(f"xatlas could not place {int(miss.sum())} chart pieces rigidly")
        hulls = int(hull.sum())
        p = new_piece
        # a piece xatlas shrank to fit (wider than the atlas) keeps xatlas's smaller scale
        common, own_scale = np.sqrt(np.abs(np.linalg.det(m))), np.sqrt(np.abs(np.linalg.det(own_m)))
        m = np.where((own_scale < common)[:, None, None], own_m, m)
        out = (np.einsum("nij,nj->ni", m[p], points - ca[p]) + cb[p]) / max(w, h)
        # xatlas may leave a sub-texel piece hanging over the atlas (tile) edge: nudge it inside
        tile = np.floor(cb / max(w, h)) if tiles else np.zeros((n_pieces, 2))
        lo = np.full((n_pieces, 2), np.inf)
        hi = np.full((n_pieces, 2), -np.inf)
        np.minimum.at(lo, p, out)
        np.maximum.at(hi, p, out)
        lo, hi = lo - tile, hi - tile
        out += (np.maximum(0.0, -lo) - np.maximum(0.0, hi - 1.0))[p]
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
                   atlas_texels=atlas_size, pieces=int(has_solid.sum()), boxed_pieces=hulls,
                   parked_triangles=int(parked.sum()),
                   split_values=int(len(uniq) - len(np.unique(new_value))))
