"""The locally injective layout of a chart (uv/untangle.py) and its use where each input map is
bad in another place (uv/shared_map._untangle)."""

from __future__ import annotations

import numpy as np
from builders import grid_mesh

from usdmorph.model import Triangulation
from usdmorph.triangles import degenerate_mask, signed_areas
from usdmorph.uv.charts import chart_labels
from usdmorph.uv.injectivity import boundary_edges, chart_faults
from usdmorph.uv.shared_map import _untangle
from usdmorph.uv.untangle import fit_onto, split_pinches, untangle


def _sheet(n=10):
    p, _c, i, uv = grid_mesh(n, n, quads=False)
    p = p.copy()
    p[:, 2] = 0.3 * np.sin(3 * p[:, 0]) * np.cos(2 * p[:, 1])  # curved: no flat layout is exact
    return p, i.reshape(-1, 3), uv


def _positive(layout, tris):
    area = signed_areas(layout[tris])
    return bool(np.all(area > 0) and not degenerate_mask(layout[tris]).any())


def _crossings(layout, tris):
    """Boundary edges of the layout that cross each other (the layout overlaps itself)."""
    count, labels = chart_labels(tris)
    edges = boundary_edges(tris)
    return int(chart_faults(layout, tris, labels, count, edges, np.zeros(len(edges), dtype=np.int64)).crossings.sum())


def _without(p, tris, drop):
    """The piece with triangles ``drop`` removed, its vertices renumbered."""
    kept = np.delete(tris, drop, axis=0)
    used = np.unique(kept)
    remap = np.full(len(p), -1)
    remap[used] = np.arange(len(used))
    return p[used], remap[kept]


def test_a_disc_is_laid_out_with_every_triangle_positive_and_little_distortion():
    p, tris, _uv = _sheet()
    layout, out_tris, origin = untangle(p, tris)
    assert np.array_equal(out_tris, tris) and np.array_equal(origin, np.arange(len(p)))
    assert _positive(layout, tris)
    area = signed_areas(layout[tris])
    # area distortion against the surface: near 1 everywhere (SLIM spreads the curvature)
    q = p[tris]
    a3 = 0.5 * np.linalg.norm(np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]), axis=1)
    ratio = (area / area.sum()) / (a3 / a3.sum())
    assert np.percentile(np.maximum(ratio, 1 / ratio), 95) < 1.5


def test_a_chart_with_holes_is_laid_out_with_the_holes_kept_open():
    p, tris, uv = _sheet(10)
    holes = [3 * 11 + 3, 6 * 11 + 7]  # two inner vertices: the triangles around each go
    q, ring = _without(p, tris, np.nonzero(np.isin(tris, holes).any(axis=1))[0])
    layout, out_tris, origin = untangle(q, ring, like=None)
    assert len(layout) == len(q) and _positive(layout, out_tris)
    assert _crossings(layout, out_tris) == 0  # neither hole overlaps the rest
    # the sheet's border is the outside: taking a hole for it would lay the chart out inside
    # out (border closed by a fan in the middle), still positive and uncrossed
    from scipy.spatial import ConvexHull

    border = np.isclose(q[:, 0], q[:, 0].min()) | np.isclose(q[:, 0], q[:, 0].max()) | \
        np.isclose(q[:, 1], q[:, 1].min()) | np.isclose(q[:, 1], q[:, 1].max())
    assert border[origin[ConvexHull(layout).vertices]].all()


def test_a_pinch_is_split_into_one_vertex_per_fan():
    p, tris, _uv = _sheet(6)
    n = 6 * 6
    cells = [2 * 6 + 2, 3 * 6 + 3]  # two cells meeting diagonally at the point (3, 3)
    q, pinched = _without(p, tris, cells + [n + c for c in cells])
    new, origin = split_pinches(pinched)
    assert len(origin) == len(q) + 1  # one point, two fans
    assert np.array_equal(origin[new], pinched)
    laid = untangle(q, pinched)
    assert laid is not None
    layout, out_tris, origin = laid
    assert _positive(layout, out_tris) and _crossings(layout, out_tris) == 0


def test_a_handle_is_left_alone():
    # a torus with one triangle taken out: a boundary, but genus 1, so no disc
    n = 8
    u, v = np.meshgrid(np.arange(n) * 2 * np.pi / n, np.arange(n) * 2 * np.pi / n, indexing="ij")
    p = np.stack([(2 + np.cos(v)) * np.cos(u), (2 + np.cos(v)) * np.sin(u), np.sin(v)], axis=-1).reshape(-1, 3)
    idx = np.arange(n * n).reshape(n, n)
    a, b = idx, np.roll(idx, -1, axis=0)
    c, d = np.roll(b, -1, axis=1), np.roll(a, -1, axis=1)
    tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    assert untangle(p, tris[1:]) is None
    assert untangle(p, tris) is None  # closed: no boundary at all


def test_fit_onto_keeps_the_charts_place_size_and_side():
    p, tris, uv = _sheet(6)
    layout, _t, _o = untangle(p, tris)
    for like in (uv * 0.2 + 0.3, (uv * [-1.0, 1.0]) * 0.2 + 0.7):  # as it was, and mirrored
        fitted = fit_onto(layout, tris, like)
        assert np.allclose(fitted.mean(axis=0), like.mean(axis=0))
        assert np.sign(signed_areas(fitted[tris]).sum()) == np.sign(signed_areas(like[tris]).sum())
        assert abs(np.abs(signed_areas(fitted[tris])).sum() / np.abs(signed_areas(like[tris])).sum() - 1) < 0.1


def _map_faults(values, tri_values):
    count, labels = chart_labels(tri_values)
    edges = boundary_edges(tri_values)
    value_chart = np.zeros(len(values), dtype=np.int64)
    value_chart[tri_values.reshape(-1)] = np.repeat(labels, 3)
    return chart_faults(values, tri_values, labels, count, edges, value_chart[edges[:, 0]])


def _bad_both_ways(p, tris, uv, collapse, fold):
    """The source piece collapses a point onto its neighbour; the target piece pushes another
    past its neighbour, folding."""
    source, target = uv.copy(), uv.copy()
    source[collapse[0]] = source[collapse[1]]
    target[fold[0]] += (target[fold[1]] - target[fold[0]]) * 3.0
    return {"source": _map_faults(source, tris), "target": _map_faults(target, tris)}, source


def test_a_chart_bad_in_both_inputs_in_other_ways_is_laid_out_afresh():
    # the better piece (the source, no fold) would leave the whole map with more degenerate
    # triangles than the target
    p, tris, uv = _sheet()
    faults, source = _bad_both_ways(p, tris, uv, (3 * 11 + 3, 3 * 11 + 2), (7 * 11 + 6, 7 * 11 + 7))
    assert faults["source"].degenerate.sum() == 2 and faults["target"].flipped.sum() > 0
    pairs = np.stack([np.arange(len(p))] * 2, axis=1)
    fresh = _untangle(source.copy(), tris.reshape(-1), _flat(len(tris)), pairs, faults, p)
    assert fresh.charts == 1 and fresh.split_values == 0
    after = _map_faults(fresh.values, fresh.corner_index.reshape(-1, 3))
    assert after.flipped.sum() == 0 and after.degenerate.sum() == 0 and after.crossings.sum() == 0


def test_pieces_of_a_chart_that_touch_at_a_corner_are_laid_out_apart():
    # two curved sheets sharing one UV value at a corner (one chart, two pieces), the second
    # with a hole; the source collapses triangles in the first, the target folds the second
    p1, t1, uv1 = _sheet(8)
    p2, t2, uv2 = _sheet(8)
    t2 = t2[~np.isin(t2, [4 * 9 + 4]).any(axis=1)]  # a hole
    corner1, corner2 = 8, 8 * 9  # (1, 0) of the first is (0, 1) of the second
    off = len(p1)
    p = np.concatenate([p1, p2 + [1.0, -1.0, 0.0]])
    uv = np.concatenate([uv1, uv2 + [1.0, -1.0]])
    t2 = t2 + off
    t2[t2 == off + corner2] = corner1
    tris = np.concatenate([t1, t2])
    count, _labels = chart_labels(tris)
    assert count == 1
    faults, source = _bad_both_ways(p, tris, uv, (3 * 9 + 3, 3 * 9 + 2), (off + 6 * 9 + 6, off + 6 * 9 + 5))
    assert faults["source"].degenerate.sum() > 0 and faults["target"].flipped.sum() > 0
    pairs = np.stack([np.arange(len(p))] * 2, axis=1)
    fresh = _untangle(source.copy(), tris.reshape(-1), _flat(len(tris)), pairs, faults, p)
    assert fresh.charts == 1 and fresh.split_values == 1  # the shared corner, copied for one piece
    assert len(fresh.values) == len(p) + 1 and len(fresh.pairs) == len(p) + 1
    after = _map_faults(fresh.values, fresh.corner_index.reshape(-1, 3))
    assert after.flipped.sum() == 0 and after.degenerate.sum() == 0 and after.crossings.sum() == 0


def _flat(t: int) -> Triangulation:
    """``t`` triangles, each its own face, whose corners are the face-vertex corners 0, 1, 2, ..."""
    return Triangulation(corners=np.arange(3 * t).reshape(-1, 3), face=np.arange(t))
