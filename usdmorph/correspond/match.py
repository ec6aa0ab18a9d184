"""The correspondence step: which of the two ways, and the surface one end to end.

``index``: vertex k of the source goes to vertex k of the target (one topology). ``surface``:
the source aligned by a similarity, bent onto the target (``fit``), each vertex projected onto
it, the landmarks met, the result measured and refused when the match is poor. The target is
then seen through the source's topology (``Match.wrapped``): its points at the source's
vertices' places and its UVs at the source's corners, so the rest of the pipeline morphs one
topology. Where a source triangle straddles a seam of the target's UV map, its corners' UVs
are in different charts: such triangles are listed (``straddles``) and their texels looked up
one by one (``warp/transfer.py``).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, UsageError, quote_path
from ..mesh import check_same_topology, convert_frame, triangulate
from ..model import MeshData, UVSet
from ..tolerances import TINY
from ..triangles import islands, weld
from . import align, reach
from .landmarks import Placed, place, read_landmarks
from .regions import closest as closest_within
from .regions import find as find_regions
from .surface import Surface

log = logging.getLogger("usdmorph")

#: the match is refused when more than this share of the target's area lies farther than
#: ``POOR_DISTANCE`` (share of its diagonal) from the fitted surface
POOR_AREA = 0.10
POOR_DISTANCE = 0.02
#: a landmark's residual at the end may be at most this share of the target's diagonal
LANDMARK_RESIDUAL = 0.005
#: an end triangle is inverted when every target triangle within this share of the diagonal of
#: the target's point under it faces the other way
INVERTED_NEAR = 0.002
#: how close the end surface should come to the target (share of its diagonal, p99 of its area)
END_TOLERANCE = 0.002
#: the dense stage after the proxy's fit (issue 26)
DENSE = True
#: target samples for the distances from the target to the fitted surface
QUALITY_SAMPLES = 20000


@dataclass(frozen=True)
class Match:
    """The surface correspondence: the target's surface, each source vertex's place on it,
    the source triangles that straddle its UV seams, and the figures for the report."""

    target: MeshData  # the target as read
    surface: Surface  # the target's triangles, in the source's frame
    target_st: np.ndarray  # (t_target, 3, 2) the target's UVs per triangle corner
    end: np.ndarray  # (n, 3) each source vertex's place on the target
    straddles: np.ndarray  # (t,) bool per source triangle
    figures: dict = field(default_factory=dict)
    fitted: np.ndarray | None = None  # (n, 3) the source bent onto the target, before projection


def same_topology(a: MeshData, b: MeshData) -> bool:
    return (len(a.points) == len(b.points) and np.array_equal(a.face_counts, b.face_counts)
            and np.array_equal(a.face_indices, b.face_indices))


def resolve(mode: str, landmarks: str | None, src: MeshData, tgt: MeshData) -> str:
    """``auto`` -> ``index`` for one topology without landmarks, else ``surface``."""
    if mode == "index" and landmarks:
        raise UsageError("--correspondence index pairs vertex k with vertex k; --landmarks needs --correspondence "
                         "surface (or auto).")
    if mode == "auto":
        return "index" if same_topology(src, tgt) and not landmarks else "surface"
    if mode == "index":
        check_same_topology(src, tgt)  # the refusal names both prims (exit 65)
    return mode


def _where(mesh: MeshData) -> str:
    return f"{quote_path(mesh.layer)} <{mesh.prim_path}>"


def _landmarks(path: str, src: MeshData, tgt: MeshData, s_surf: Surface, t_surf: Surface) -> Placed:
    def to_source_frame(p):
        return convert_frame(p, tgt.up_axis, tgt.meters_per_unit, src.up_axis, src.meters_per_unit)[0]

    return place(read_landmarks(path), path, s_surf, t_surf, src.prim_path, tgt.prim_path, to_source_frame)


def _alignment(s_surf: Surface, t_surf: Surface, placed: Placed | None, start=None) -> align.Similarity:
    if placed is not None and align.spans_plane(placed.source_point, s_surf.diagonal):
        return align.from_landmarks(placed.source_point, placed.target_point, s_surf, t_surf)
    if start is not None:
        return align.from_start(start, s_surf, t_surf)
    return align.automatic(s_surf, t_surf)


def _meet_landmarks(end: np.ndarray, tris: np.ndarray, placed: Placed) -> np.ndarray:
    """Move each landmark's source triangle so that its point lands on its target exactly."""
    out = end.copy()
    for k in range(len(placed)):
        corners = tris[placed.source_tri[k]]
        now = placed.source_bary[k] @ out[corners]
        out[corners] += placed.target_point[k] - now
    return out


def _distances(d: np.ndarray, w: np.ndarray, diagonal: float) -> dict:
    share = d / max(diagonal, TINY)
    order = np.argsort(share)
    cum = np.cumsum(w[order]) / max(w.sum(), TINY)
    def quantile(q: float) -> float:
        return float(share[order][min(np.searchsorted(cum, q), len(order) - 1)]) if len(order) else 0.0

    return {"mean": float(w @ share / max(w.sum(), TINY)), "p95": quantile(0.95), "p99": quantile(0.99),
            "max": float(share.max()) if len(share) else 0.0}


def measure(end: np.ndarray, fitted: np.ndarray, tris: np.ndarray, target: Surface, projected: np.ndarray) -> dict:
    """Distances both ways (shares of the target's diagonal), the target's area the fitted and
    the end surfaces come near, and the triangles the end turns inside out."""
    diag = target.diagonal
    ones = np.ones(len(end))
    fitted_surf, end_surf = Surface(fitted, tris), Surface(end, tris)
    samples, w = target.samples(QUALITY_SAMPLES, seed=5)
    to_fitted = fitted_surf.closest(samples).distance
    to_end = end_surf.closest(samples).distance
    covered = float(w @ (to_fitted <= POOR_DISTANCE * diag))
    # and the other way: the end surface's area near the target (a source torn across a gap
    # between two of the target's parts bridges it with triangles far from any)
    e_samples, e_w = end_surf.samples(QUALITY_SAMPLES, seed=6)
    from_end = target.closest(e_samples).distance
    on_target = float(e_w @ (from_end <= POOR_DISTANCE * diag))
    # a triangle is inverted when it faces against the target's surface under it (every target
    # triangle near it faces the other way), the target's winding as a whole reconciled first
    inverted = reach.against_target(end_surf, target, INVERTED_NEAR)
    return {
        "fitted_to_target": _distances(projected, ones, diag),  # each fitted vertex's distance to its projection
        "target_to_fitted": _distances(to_fitted, w, diag),
        "target_to_end": _distances(to_end, w, diag),
        "target_covered": covered,
        "end_to_target": _distances(from_end, e_w, diag),
        "end_on_target": on_target,
        "inverted_triangles": int(inverted.sum()),
        "inverted_share": float(inverted.mean()) if len(inverted) else 0.0,
        "inverted_area_share": float(end_surf.areas @ inverted / max(end_surf.area, TINY)),
    }


def _wrapped(src: MeshData, tgt: MeshData, end: np.ndarray, hit_tri, hit_bary, target_st):
    """The target through the source's topology: points ``end``, UVs at the source's corners."""
    st_vertex = np.einsum("nk,nkd->nd", hit_bary, target_st[hit_tri])  # (n, 2) per source vertex
    corner_st = st_vertex[src.face_indices]
    uv = UVSet(name=tgt.uv.name, values=corner_st, corner_index=np.arange(len(corner_st), dtype=np.int64),
               interpolation="faceVarying")
    return dataclasses.replace(tgt, points=end, face_counts=src.face_counts, face_indices=src.face_indices, uv=uv,
                               orientation=src.orientation)


def surface_match(src: MeshData, tgt: MeshData, src_tris: np.ndarray, landmarks: str | None,
                  progress=None, poor: str = "refuse", start=None, tolerance: float = END_TOLERANCE,
                  regions: str = "auto") -> tuple[MeshData, Match]:
    """The surface correspondence of ``src`` onto ``tgt`` (both in the source's frame):
    (the wrapped target, the match). A poor match (``_judge``) raises ``InputError`` (``poor``
    "refuse"), is logged ("warn": ``--accept-poor-match``) or passes ("ignore": a part of a whole
    asset, judged with the whole). ``start``: a similarity to refine instead of the automatic
    alignment's candidates (a part of a whole asset: the wholes' alignment)."""
    from .fit import nonrigid, thin_plate  # scipy's interpolate and spatial: 0.5 s, for this step only

    started = time.perf_counter()
    t_tri = triangulate(tgt.face_counts).corners
    t_surf = Surface(tgt.points, tgt.face_indices[t_tri])
    vtris = src.face_indices[src_tris]
    s_surf = Surface(src.points, vtris)
    placed = _landmarks(landmarks, src, tgt, s_surf, t_surf) if landmarks else None
    parts = find_regions(src, tgt, triangulate(src.face_counts).face, triangulate(tgt.face_counts).face, regions)
    if parts is not None:  # a whole asset's mesh pairs are listed at debug level: one line each would be many
        log.log(logging.DEBUG if poor == "ignore" else logging.INFO, "regions of %s: %s", src.prim_path,
                ", ".join(f"{a} onto {b}" for a, b in parts.names))
    within: dict = {}

    def near(points):  # each vertex's closest point on the target (on its part's namesake)
        if parts is None:
            return t_surf.closest(points)
        return closest_within(t_surf, points, parts.vertex_labels(vtris, len(points)), parts.target, within)
    sim = _alignment(s_surf, t_surf, placed, start)
    aligned = sim.apply(src.points)
    lm = None
    if placed is not None:
        at = Surface(aligned, vtris).at(placed.source_tri, placed.source_bary)
        aligned = thin_plate(aligned, at, placed.target_point)
        lm = (placed.source_tri, placed.source_bary, placed.target_point)
    fitted, solve = nonrigid(s_surf, aligned, t_surf, lm, progress=progress, regions=parts)
    fixed = None
    if placed is not None:
        fixed = np.zeros(len(src.points), bool)
        fixed[vtris[placed.source_tri].ravel()] = True
    if DENSE:
        fitted, dense = reach.arap_fit(fitted, vtris, t_surf, fixed=fixed, rest=sim.apply(src.points), regions=parts,
                                       progress=(lambda k: progress(f"bend {k}")) if progress else None)
        solve.update(dense)
    hit = near(fitted)
    end = hit.point
    if DENSE:
        end, pulled = reach.pull(end, vtris, t_surf, fixed=fixed, tolerance=tolerance, regions=parts,
                                 progress=(lambda k: progress(f"pull {k}")) if progress else None)
        solve.update(pulled)
        hit = near(end)
        end = hit.point
    if placed is not None:
        end = _meet_landmarks(end, vtris, placed)
    target_st = tgt.uv.corners()[t_tri]
    figures = measure(end, fitted, vtris, t_surf, hit.distance)
    figures = {"method": "surface", "alignment": sim.figures(), **solve, **figures, "end_tolerance": tolerance}
    if parts is not None:
        figures["regions"] = parts.figures()
    if placed is not None:
        residual = np.linalg.norm(Surface(end, vtris).at(placed.source_tri, placed.source_bary) - placed.target_point,
                                  axis=1) / max(t_surf.diagonal, TINY)
        figures["landmarks"] = [{"name": n, "residual": float(r), "snapped": [float(v) for v in s]}
                                for n, r, s in zip(placed.names, residual, placed.snapped / max(t_surf.diagonal, TINY))]
    if poor != "ignore" and (1.0 - figures["target_covered"] > POOR_AREA or 1.0 - figures["end_on_target"] > POOR_AREA):
        hint = ("give landmarks (--landmarks FILE.json) on the feature parts" if placed is None
                else "add landmarks where the shapes differ most")
        _judge(f"{_where(src)} does not match {_where(tgt)} well enough", figures,
               f"alignment residual {sim.residual:.2%}", hint, poor)
    ambiguous = judge_alignment(sim, s_surf, src, tgt, poor)  # a close fit, but was it turned the right way?
    if ambiguous:
        figures["alignment"]["ambiguous"] = ambiguous
    labels = islands(weld(tgt.uv, tgt.face_indices).corner_index[t_tri])[1]  # charts of a map written per corner
    corner_island = labels[hit.tri][vtris]
    straddles = ~((corner_island[:, 0] == corner_island[:, 1]) & (corner_island[:, 1] == corner_island[:, 2]))
    figures["straddling_triangles"] = int(straddles.sum())
    figures["shared_map_from"] = "source"  # the target's UVs jump at its seams (pipeline.build_shared)
    figures["time_s"] = round(time.perf_counter() - started, 3)
    wrapped = _wrapped(src, tgt, end, hit.tri, hit.bary, target_st)
    match = Match(target=tgt, surface=t_surf, target_st=target_st, end=end, straddles=straddles, figures=figures,
                  fitted=fitted)
    return wrapped, match


def _judge(what: str, figures: dict, detail: str, hint: str, poor: str) -> None:
    """A poor match's one line: raised as an ``InputError`` (``poor`` "refuse"), or logged as a
    warning when the user accepts it ("warn")."""
    if 1.0 - figures["target_covered"] > POOR_AREA:
        figure = (f"{1.0 - figures['target_covered']:.0%} of the target's area lies farther than {POOR_DISTANCE:.0%} of "
                  f"its diagonal from the fitted source (at most {POOR_AREA:.0%} may); mean distance "
                  f"{figures['target_to_fitted']['mean']:.2%}; {detail}")
    else:
        figure = (f"{1.0 - figures['end_on_target']:.0%} of the end surface's area lies farther than "
                  f"{POOR_DISTANCE:.0%} of the target's diagonal from the target (at most {POOR_AREA:.0%} may): the source "
                  f"is stretched across a gap the target does not bridge; {detail}")
    _poor(what, figure, hint, poor)


def _poor(what: str, figure: str, hint: str, poor: str) -> None:
    if poor == "warn":
        log.warning("%s: %s; written as it is (--accept-poor-match)", what, figure)
        return
    raise InputError(f"{what}: {figure}; {hint}, or pass --accept-poor-match to write it as it is.")


def judge_alignment(sim: align.Similarity, s_surf: Surface, src: MeshData, tgt: MeshData, poor: str) -> dict | None:
    """An automatic alignment that is a guess (``align.ambiguity``) is a poor match: refused
    (or warned about) with its figures. Returns the figures for the report, or None."""
    if poor == "ignore" or sim.method != "automatic":
        return None
    rival = align.ambiguity(sim, s_surf)
    if rival is None:
        return None
    residual, angle, apart = rival
    figures = {"rival_turn_degrees": round(angle, 1), "rival_residual": residual, "residual": sim.residual,
               "source_apart": apart}
    _poor(f"{_where(src)} cannot be turned onto {_where(tgt)} with any certainty",
          f"turned a further {angle:.0f} degrees it fits {residual / max(sim.residual, TINY) - 1.0:.1%} worse only "
          f"(a rival within {align.AMBIGUOUS:.0%} is a guess), and that turn moves the source {apart:.1%} of its "
          "diagonal from where the chosen one puts it",
          "give landmarks (--landmarks FILE.json) on parts both share (a nose, a tail), which also fix its facing",
          poor)
    return figures
def part_of(mesh: MeshData, part) -> MeshData:
    """One part of a whole asset's side as a mesh of its own (its points, faces, and the side's
    UV values at its corners, so its UVs stay the side's atlas)."""
    (p0, p1), (f0, f1), (c0, c1) = part.points, part.faces, part.corners
    uv = UVSet(name=mesh.uv.name, values=mesh.uv.values, corner_index=mesh.uv.corner_index[c0:c1],
               interpolation="faceVarying")
    return dataclasses.replace(mesh, prim_path=part.prim_path, points=mesh.points[p0:p1],
                               face_counts=mesh.face_counts[f0:f1], face_indices=mesh.face_indices[c0:c1] - p0,
                               uv=uv, parts=(), looks=(), subsets=part.subsets)


def pair_parts(src: MeshData, tgt: MeshData, poor: str = "refuse") -> tuple[list[tuple[int, int]], align.Similarity] | None:
    """Which target mesh each source mesh goes onto, when both sides are whole assets of as
    many meshes: after the similarity that aligns the wholes, the assignment of least total cost
    (centroid distance as a share of the target's diagonal, plus the log of the area ratio), so
    a body goes onto the body and each wheel onto the wheel nearest its place; with the wholes'
    alignment, which each pair's fit starts from. None otherwise."""
    if not (src.parts and tgt.parts) or len(src.parts) != len(tgt.parts):
        return None
    from scipy.optimize import linear_sum_assignment

    s_tri, t_tri = (triangulate(m.face_counts).corners for m in (src, tgt))
    s_surf = Surface(src.points, src.face_indices[s_tri])
    t_surf = Surface(tgt.points, tgt.face_indices[t_tri])
    sim = align.automatic(s_surf, t_surf)
    judge_alignment(sim, s_surf, src, tgt, poor)
    aligned = sim.apply(src.points)

    def centroids(mesh, points, tris):
        faces = np.repeat(np.arange(len(mesh.face_counts)), np.maximum(mesh.face_counts - 2, 0))
        p = points[mesh.face_indices[tris]]
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        out = []
        for part in mesh.parts:
            mine = (faces >= part.faces[0]) & (faces < part.faces[1])
            a = area[mine]
            out.append((a @ p[mine].mean(axis=1) / max(a.sum(), TINY), max(a.sum(), TINY)))
        return out

    sc, tc = centroids(src, aligned, s_tri), centroids(tgt, tgt.points, t_tri)
    cost = np.array([[np.linalg.norm(a - b) / max(t_surf.diagonal, TINY) + abs(np.log(sa / ta)) for b, ta in tc]
                     for a, sa in sc])
    rows, cols = linear_sum_assignment(cost)
    return [(int(r), int(c)) for r, c in zip(rows, cols)], sim


def surface_match_parts(src: MeshData, tgt: MeshData, pairs, progress=None, poor: str = "refuse",
                        start=None, tolerance: float = END_TOLERANCE, regions: str = "auto") -> tuple[MeshData, Match]:
    """``surface_match`` mesh by mesh (``pair_parts``), the results joined: one surface, one
    match, measured on the whole. A pair that matches poorly is refused by name."""
    started = time.perf_counter()
    ends, fitted, corner_st, straddles, fits = [], [], [], [], []
    for k, (i, j) in enumerate(pairs):
        s_part, t_part = part_of(src, src.parts[i]), part_of(tgt, tgt.parts[j])
        log.info("fitting %s onto %s", src.parts[i].name, tgt.parts[j].name)
        wrapped, match = surface_match(s_part, t_part, triangulate(s_part.face_counts).corners, None,
                                       progress=(lambda step, k=k: progress(f"{k + 1}/{len(pairs)}, {step}"))
                                       if progress else None, poor="ignore", start=start, tolerance=tolerance,
                                       regions=regions)
        ends.append(match.end)
        fitted.append(match.fitted)
        corner_st.append(wrapped.uv.values[wrapped.uv.corner_index])
        straddles.append(match.straddles)
        fits.append({"source": src.parts[i].name, "target": tgt.parts[j].name, "alignment": match.figures["alignment"],
                     "target_covered": match.figures["target_covered"],
                     "target_to_end_mean": match.figures["target_to_end"]["mean"]})
    end, bent = np.concatenate(ends), np.concatenate(fitted)
    t_tri = triangulate(tgt.face_counts).corners
    t_surf = Surface(tgt.points, tgt.face_indices[t_tri])
    vtris = src.face_indices[triangulate(src.face_counts).corners]
    figures = measure(end, bent, vtris, t_surf, np.linalg.norm(bent - end, axis=1))
    if poor != "ignore" and (1.0 - figures["target_covered"] > POOR_AREA
                             or 1.0 - figures["end_on_target"] > POOR_AREA):  # judged on the whole, as one mesh is
        worst = min(fits, key=lambda f: f["target_covered"])
        _judge(f"{_where(src)} does not match {_where(tgt)} well enough, mesh by mesh", figures,
               f"the worst pair, {worst['source']} onto {worst['target']}, covers {worst['target_covered']:.0%} of its "
               "target mesh", "give landmarks (--landmarks FILE.json) on the feature parts", poor)
    figures = {"method": "surface", "alignment": {"method": "automatic, mesh by mesh"}, "by_mesh": fits, **figures,
               "end_tolerance": tolerance,
               "straddling_triangles": int(np.concatenate(straddles).sum()), "shared_map_from": "source",
               "time_s": round(time.perf_counter() - started, 3)}
    st = np.concatenate(corner_st)
    uv = UVSet(name=tgt.uv.name, values=st, corner_index=np.arange(len(st), dtype=np.int64), interpolation="faceVarying")
    wrapped = dataclasses.replace(tgt, points=end, face_counts=src.face_counts, face_indices=src.face_indices, uv=uv,
                                  orientation=src.orientation)
    match = Match(target=tgt, surface=t_surf, target_st=tgt.uv.corners()[t_tri], end=end,
                  straddles=np.concatenate(straddles), figures=figures, fitted=bent)
    return wrapped, match
