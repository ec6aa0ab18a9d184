"""The shared UV map by either method, and its quality report.

``rotate`` is the thesis's (``uv/rotate.build_shared_uv``). ``arap``: cut the mesh into charts
along both maps' seams (``charts``), align each chart's source piece onto its target piece,
interpolate as rigidly as possible (``arap``), repair any chart that still folds or overlaps
itself from the better input piece (``injectivity``), and pack the charts into [0, 1]²
(``packing``). Both methods are then measured the same way (``uv/quality``).
"""

from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from ..mesh import triangle_adjacency
from ..model import SharedUV, Triangulation, UVSet
from ..options import UV_METHODS
from ..tolerances import TINY
from ..triangles import signed_areas, weld
from ..udim import tiles_used, udim_layout
from . import arap
from . import quality as uv_quality
from .charts import align_charts, chart_labels, chart_orientation
from .injectivity import boundary_edges, chart_faults, repair_chart
from .packing import chart_shares, pack
from .rotate import build_shared_uv, estimate_rotation, shared_corner_index
from .untangle import edge_pieces, fit_onto, untangle

log = logging.getLogger("usdmorph")

#: what build_shared_map implements (the option table's UV_METHODS must list the same: tested)
METHODS = ("arap", "rotate")
DEFAULT_UV_METHOD = UV_METHODS[0]


def _value_chart(tri_values: np.ndarray, labels: np.ndarray, count: int) -> np.ndarray:
    out = np.zeros(count, dtype=np.int64)
    out[tri_values.reshape(-1)] = np.repeat(labels, 3)
    return out


def _surface(points_src: np.ndarray, points_tgt: np.ndarray, tri_points: np.ndarray):
    """Rest frames of the triangles: the source's 3D triangles, the target's where the
    source's have no area."""
    rest, area = arap.rest_frames(points_src, tri_points)
    if np.any(area <= 0):
        rest_t, area_t = arap.rest_frames(points_tgt, tri_points)
        use = (area <= 0) & (area_t > 0)
        rest[use], area[use] = rest_t[use], area_t[use]
    return rest, area


def _arap_layout(s_vals, t_vals, tri_values, labels, count, k, rest, area3d, blend):
    """(k, 2) ARAP layout of every chart in the target pieces' frames, and a function that
    re-solves one chart with some triangles held to a given shape (for the repair)."""
    grad = arap.gradient_basis(rest, area3d)
    s_tri, t_tri = s_vals[tri_values], t_vals[tri_values]
    j_s, j_t = arap.jacobians(s_tri, grad), arap.jacobians(t_tri, grad)
    _d, good_s = chart_orientation(s_tri, labels, count)
    _d, good_t = chart_orientation(t_tri, labels, count)
    good_s &= arap.plausible(j_s, labels, count, area3d)
    good_t &= arap.plausible(j_t, labels, count, area3d)
    adjacency = triangle_adjacency(tri_values)
    ideal = arap.ideal_jacobians(j_s, j_t, good_s, good_t, blend,
                                 unwrap=lambda gamma, use: arap.unwrap_angles(gamma, use, adjacency, labels, area3d))
    weight = area3d * np.where(good_s | good_t, 1.0, arap.BAD_WEIGHT)
    start = (1.0 - blend) * s_vals + blend * t_vals
    values = arap.solve(tri_values, k, grad, weight, ideal, start)

    def resolve(chart: int, stiff: np.ndarray, start_values: np.ndarray, local_tri: np.ndarray, tri_ids: np.ndarray):  # noqa: ARG001 - repair_chart's callback
        """Re-solve chart ``chart`` (its triangles ``tri_ids``, local values) with the
        ``stiff`` ones held to their shape in ``start_values``."""
        g = grad[tri_ids]
        want = ideal[tri_ids].copy()
        # held: the start's stretch, turned the way the interpolation turns the triangle
        want[stiff] = arap.turned_like(want[stiff], arap.jacobians(start_values[local_tri[stiff]], g[stiff]))
        w = weight[tri_ids] * np.where(stiff, 10.0, 1.0)
        return arap.solve(local_tri, len(start_values), g, w, want, start_values)

    return values, resolve


def build_arap(source: UVSet, target: UVSet, tris: Triangulation, points_src: np.ndarray, points_tgt: np.ndarray,
               face_indices: np.ndarray, blend: float, size: int, padding: int | None = None,
               tiles: int = 0, known: dict | None = None) -> tuple[SharedUV, dict]:
    """The ``arap`` shared map (module docstring); returns it and the per-step facts.
    ``padding``: texels between charts (default ``packing.default_padding(size)``); ``tiles``:
    pack into that many UDIM tiles of ``size``² instead of [0, 1]² (``packing.pack``).
    ``known``: filled with "shared" -> (charts, labels, faults) of the map made, for ``assess``."""
    pairs, corner_index, interpolation = shared_corner_index(source, target)
    tri_values = corner_index[tris.corners]
    k = len(pairs)
    count, labels = chart_labels(tri_values)
    value_chart = _value_chart(tri_values, labels, k)
    rest, area3d = _surface(points_src, points_tgt, face_indices[tris.corners])
    src_vals, t_vals = source.values[pairs[:, 0]], target.values[pairs[:, 1]]
    align = align_charts(src_vals[tri_values], t_vals[tri_values], labels, count, np.maximum(area3d, TINY))
    s_vals = align.apply(src_vals, value_chart)
    values, resolve = _arap_layout(s_vals, t_vals, tri_values, labels, count, k, rest, area3d, blend)

    edges = boundary_edges(tri_values)
    edge_chart = value_chart[edges[:, 0]]
    faults = {name: chart_faults(v, tri_values, labels, count, edges, edge_chart)
              for name, v in (("shared", values), ("source", s_vals), ("target", t_vals))}
    # the better piece of each chart: injective first (folds and crossings), then the fewest
    # degenerate triangles, then the end of the morph the blend is nearer to
    def rank(f):
        return (f.flipped + f.crossings) * (len(tri_values) + 1) + f.degenerate

    r_src, r_tgt = rank(faults["source"]), rank(faults["target"])
    better = np.where(r_src == r_tgt, 0 if blend < 0.5 else 1, np.where(r_src < r_tgt, 0, 1))
    worse = np.zeros(count, dtype=bool)
    for c in range(count):
        best = faults["source"] if better[c] == 0 else faults["target"]
        sh = faults["shared"]
        worse[c] = (sh.flipped[c] > best.flipped[c] or sh.degenerate[c] > best.degenerate[c]
                    or sh.crossings[c] > best.crossings[c])
    repairs = []
    if np.any(worse):
        order = np.argsort(labels, kind="stable")
        bounds = np.searchsorted(labels[order], np.arange(count + 1))
        for c in np.nonzero(worse)[0]:
            tri_ids = order[bounds[c]:bounds[c + 1]]
            vals, local = np.unique(tri_values[tri_ids], return_inverse=True)
            local = local.reshape(-1, 3)
            begin = (s_vals if better[c] == 0 else t_vals)[vals]
            fixed, step, rounds = repair_chart(
                begin, values[vals], local,
                lambda stiff, start_values, c=c, local=local, tri_ids=tri_ids: resolve(c, stiff, start_values, local, tri_ids))
            values[vals] = fixed
            repairs.append({"chart": int(c), "triangles": len(tri_ids), "start": ("source", "target")[better[c]],
                            "step": round(float(step), 4), "rounds": int(rounds)})
        log.info("repaired %d of %d charts that folded or overlapped after the interpolation", len(repairs), count)
    value_points = np.zeros((k, 3))
    value_points[corner_index] = points_src[face_indices]
    fresh = _untangle(values, corner_index, tris, pairs, faults, value_points)
    values, corner_index, pairs = fresh.values, fresh.corner_index, fresh.pairs
    if fresh.split_values:
        tri_values = corner_index[tris.corners]
        count, labels = chart_labels(tri_values)

    src_area = np.bincount(labels, weights=np.abs(signed_areas(source.values[pairs[:, 0]][tri_values])), minlength=count)
    tgt_area = np.bincount(labels, weights=np.abs(signed_areas(target.values[pairs[:, 1]][tri_values])), minlength=count)
    packed = pack(values, corner_index, tris, labels, count, chart_shares(src_area, tgt_area, blend), size, padding,
                  tiles)
    out_values, out_index = packed.values, packed.corner_index
    if interpolation == "vertex" and packed.split_values == 0 and fresh.split_values == 0:
        # one value per point still: keep a vertex primvar, in point order
        full = np.zeros((len(source.values), 2))
        full[pairs[:, 0][corner_index]] = out_values[out_index]
        out_values, out_index = full, pairs[:, 0][corner_index]
    else:
        interpolation = "faceVarying"
    count, labels = chart_labels(out_index[tris.corners])
    final = faults_of(out_values, out_index, tris, labels, count)
    if known is not None:
        known["shared"] = (count, labels, final)
    shared = SharedUV(
        values=out_values, corner_index=out_index, interpolation=interpolation, method="arap", blend=float(blend),
        rotation_degrees=float(np.degrees(estimate_rotation(source.corners()[tris.corners], target.corners()[tris.corners]))),
        flipped=int(final.flipped.sum()), degenerate=int(final.degenerate.sum()),
        charts=int(count), mirrored_charts=int(align.mirrored.sum()), repaired_charts=len(repairs),
    )
    facts = {
        "charts": int(count),
        "mirrored_charts": int(align.mirrored.sum()),
        # the repairs, the smallest steps (the most held back) first, at most 20 listed
        "repaired_charts": {"count": len(repairs), "charts": sorted(repairs, key=lambda r: r["step"])[:20]},
        "untangled_charts": fresh.charts,
        "packed_pieces": packed.pieces,
        "boxed_pieces": packed.boxed_pieces,
        "parked_triangles": packed.parked_triangles,
        "split_values": packed.split_values,
        "padding_texels": round(packed.padding_texels, 3),
        "atlas_texels": list(packed.atlas_texels),
        "boundary_crossings": int(final.crossings.sum()),
    }
    return shared, facts


@dataclass(frozen=True)
class Untangled:
    """What ``_untangle`` made of the map: the values (some appended where a chart's pieces
    that touched at a corner were laid out apart), their corner index, the input pair of each
    value, and how many charts it laid out."""

    values: np.ndarray
    corner_index: np.ndarray
    pairs: np.ndarray
    charts: int
    split_values: int


def _fault_totals(f) -> np.ndarray:
    """(folds, degenerate triangles, boundary crossings) summed over a map's charts."""
    return np.array([f.flipped.sum(), f.degenerate.sum(), f.crossings.sum()])


def _totals(values: np.ndarray, tri_values: np.ndarray):
    """A whole map's fault totals (``_fault_totals``), its per-chart faults and chart labels."""
    count, labels = chart_labels(tri_values)
    edges = boundary_edges(tri_values)
    f = chart_faults(values, tri_values, labels, count, edges, _value_chart(tri_values, labels, len(values))[edges[:, 0]])
    return _fault_totals(f), f, labels


def _untangle(values: np.ndarray, corner_index: np.ndarray, tris: Triangulation, pairs: np.ndarray, faults: dict,
              value_points: np.ndarray) -> Untangled:
    """Where the whole map still has more folds, degenerate triangles or boundary crossings
    than the better input map (each input bad in another chart), lay the charts that carry
    them out afresh, locally injective (``untangle``), most faults first, until it has no more.
    A chart's pieces (joined through edges) are laid out one by one; where two of them share a
    value at a corner, the later one gets a copy of it. A chart is kept laid out afresh only
    where that leaves the whole map with fewer faults and none more of any kind."""
    best = np.minimum(_fault_totals(faults["source"]), _fault_totals(faults["target"]))
    tri_values = corner_index[tris.corners]
    now, per, labels = _totals(values, tri_values)
    if np.all(now <= best):
        return Untangled(values, corner_index, pairs, 0, 0)
    count = int(labels.max(initial=-1)) + 1
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(count + 1))
    per_chart = per.flipped + per.degenerate + per.crossings
    done, split = 0, 0
    for c in np.argsort(-per_chart, kind="stable"):
        if per_chart[c] == 0 or np.all(now <= best):
            break
        tri_ids = order[bounds[c]:bounds[c + 1]]
        trial = _chart_afresh(values, corner_index, tris, tri_ids, value_points)
        if trial is None:
            continue
        t_values, t_index, copied = trial
        after, _f, _l = _totals(t_values, t_index[tris.corners])
        if np.all(after <= now) and after.sum() < now.sum():
            values, corner_index, now = t_values, t_index, after
            pairs = np.concatenate([pairs, pairs[copied]])
            value_points = np.concatenate([value_points, value_points[copied]])
            done, split = done + 1, split + len(copied)
    if done:
        log.info("laid out %d charts afresh (locally injective): each input map was bad in them in another way", done)
    return Untangled(values, corner_index, pairs, done, split)


def _chart_afresh(values, corner_index, tris, tri_ids, value_points):
    """(values, corner_index, the values copied) with chart ``tri_ids`` laid out afresh piece
    by piece, each piece fitted onto where it was; None when a piece cannot be."""
    chart_tris = corner_index[tris.corners[tri_ids]]
    n_pieces, piece = edge_pieces(chart_tris)
    base = len(values)
    values, corner_index = values.copy(), corner_index.copy()
    owner: dict[int, tuple[int, int]] = {}  # value -> the (piece, vertex) that took it
    copied, extra = [], []
    for j in range(n_pieces):
        mine = np.nonzero(piece == j)[0]
        vals, local = np.unique(chart_tris[mine], return_inverse=True)
        local = local.reshape(-1, 3)
        laid = untangle(value_points[vals], local, values[vals])
        if laid is None:
            return None
        layout, local, origin = laid
        mine_vals = vals[origin]
        fitted = fit_onto(layout, local, values[mine_vals])
        slots = mine_vals.copy()
        for i, v in enumerate(mine_vals.tolist()):
            if owner.setdefault(v, (j, i)) != (j, i):  # another piece or fan took this value: a copy
                slots[i] = base + len(copied)
                copied.append(v)
                extra.append(fitted[i])
            else:
                values[v] = fitted[i]
        corner_index[tris.corners[tri_ids[mine]]] = slots[local]
    if extra:
        values = np.concatenate([values, np.asarray(extra)])
    return values, corner_index, np.asarray(copied, dtype=np.int64)


def faults_of(values: np.ndarray, corner_index: np.ndarray, tris: Triangulation, labels: np.ndarray, count: int):
    tri_values = corner_index[tris.corners]
    edges = boundary_edges(tri_values)
    value_chart = np.zeros(len(values), dtype=np.int64)
    value_chart[tri_values.reshape(-1)] = np.repeat(labels, 3)
    return chart_faults(values, tri_values, labels, count, edges, value_chart[edges[:, 0]])


def build_shared_map(source: UVSet, target: UVSet, tris: Triangulation, points_src: np.ndarray,
                     points_tgt: np.ndarray, face_indices: np.ndarray, *, method: str = DEFAULT_UV_METHOD,
                     blend: float = 0.5, size: int = 1024, input_sizes=((1024, 1024), (1024, 1024)),
                     padding: int | None = None, tiles: int = 0) -> SharedUV:
    """Build the shared map by ``method`` and attach its quality report (``SharedUV.quality``).
    ``tiles``: lay the charts out over that many UDIM tiles of ``size``² (``arap`` only)."""
    if method not in METHODS:
        raise ValueError(f"unknown uv method {method!r}; choose from {', '.join(METHODS)}")
    source, target = weld(source, face_indices), weld(target, face_indices)
    if method == "rotate" and tiles:
        raise ValueError("UDIM output needs the arap method, which packs charts")
    known: dict = {}
    # the input maps' own charts and faults need neither the other map nor the shared one: they
    # are measured in a second thread while the map is built (numpy and scipy release the GIL)
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="usdmorph-assess") as pool:
        inputs = pool.submit(lambda: {name: own_faults(m, tris) for name, m in (("source", source), ("target", target))})
        if method == "rotate":
            shared, facts = build_shared_uv(source, target, tris, blend=blend), {}
        else:  # arap
            shared, facts = build_arap(source, target, tris, points_src, points_tgt, face_indices, blend, size, padding,
                                       tiles, known=known)
        known.update(inputs.result())
        grid = udim_layout(tiles_used(shared.corners()[tris.corners])) if tiles else (1, 1)
        quality = assess(shared, source, target, tris, points_src, face_indices, size, input_sizes, facts, grid,
                         known=known, pool=pool)
    return replace(shared, quality=quality)



def own_faults(m: UVSet, tris: Triangulation):
    """(charts, labels, faults) of a map against its own islands."""
    count, labels = chart_labels(m.corner_index[tris.corners])
    return count, labels, faults_of(m.values, m.corner_index, tris, labels, count)


def assess(shared: SharedUV, source: UVSet, target: UVSet, tris: Triangulation, points: np.ndarray,
           face_indices: np.ndarray, size: int, input_sizes, facts: dict, grid: tuple[int, int] = (1, 1), *,
           known: dict | None = None, pool: ThreadPoolExecutor | None = None) -> dict:
    """The quality report of ``shared`` against both input maps (``uv/quality``). ``size``: one
    tile's side; ``grid``: the (columns, rows) of UDIM tiles the shared map spans. ``known``:
    "source" / "target" / "shared" -> ``own_faults`` already measured; ``pool``: a thread for
    the source's distortion while this one measures the target's."""
    _rest, area3d = arap.rest_frames(points, face_indices[tris.corners])
    sh_tri = shared.corners()[tris.corners]
    maps = {"source": source.corners()[tris.corners], "target": target.corners()[tris.corners]}
    # each map against its own islands (the shared map's islands are its charts)
    own, charts = {}, {}
    for name, m in (("source", source), ("target", target), ("shared", shared)):
        count, labels, faults = (known or {}).get(name) or own_faults(m, tris)
        charts[name], own[name] = (count, labels), faults
    count, labels = charts["shared"]
    # numpy only (no parallel kernel), so safe beside this thread: the source's in the pool
    pending = pool.submit(uv_quality.distortion, sh_tri, maps["source"], area3d) if pool is not None else None
    spread = {"target": uv_quality.distortion(sh_tri, maps["target"], area3d)}
    spread["source"] = pending.result() if pending is not None else uv_quality.distortion(sh_tri, maps["source"], area3d)
    lo, hi = sh_tri.reshape(-1, 2).min(axis=0), sh_tri.reshape(-1, 2).max(axis=0)
    cols, rows = grid
    tiled = sh_tri / np.array([cols, rows], dtype=np.float64)  # the tiles side by side in [0, 1]²
    quality = {
        "charts": int(count),
        "flipped_triangles": int(own["shared"].flipped.sum()),
        "degenerate_triangles": int(own["shared"].degenerate.sum()),
        "boundary_crossings": int(own["shared"].crossings.sum()),
        "overlap": round(uv_quality.overlap(tiled, (cols * size, rows * size)), 6),
        "space_used": round(float(np.abs(signed_areas(tiled)).sum()), 6),
        "inside_unit_square": bool(lo.min() >= 0.0 and hi.max() <= 1.0),  # False for UDIM tiles
        "inputs": {},
    }
    for (name, tri), in_size in zip(maps.items(), input_sizes):
        quality["inputs"][name] = {
            "islands": int(charts[name][0]),
            "flipped_triangles": int(own[name].flipped.sum()),
            "degenerate_triangles": int(own[name].degenerate.sum()),
            "boundary_crossings": int(own[name].crossings.sum()),
            "overlap": round(uv_quality.overlap(tri, tuple(min(int(s), 2048) for s in in_size)), 6),
            "distortion": spread[name],
            "texel_density_retained": uv_quality.density_retained(sh_tri, tri, labels, count, area3d, size, tuple(in_size)),
        }
    quality.update(facts)
    return quality
