"""The locally injective layout of a chart (uv/untangle.py) and its use where each input map is
bad in another place (uv/shared_map._untangle)."""

from __future__ import annotations

import numpy as np
from builders import grid_mesh

from usdmorph.triangles import degenerate_mask, signed_areas
from usdmorph.uv.charts import chart_labels
from usdmorph.uv.injectivity import boundary_edges, chart_faults
from usdmorph.uv.shared_map import _untangle
from usdmorph.uv.untangle import fit_onto, untangle


def _sheet(n=10):
    p, _c, i, uv = grid_mesh(n, n, quads=False)
    p = p.copy()
    p[:, 2] = 0.3 * np.sin(3 * p[:, 0]) * np.cos(2 * p[:, 1])  # curved: no flat layout is exact
    return p, i.reshape(-1, 3), uv


def test_a_disc_is_laid_out_with_every_triangle_positive_and_little_distortion():
    p, tris, _uv = _sheet()
    layout = untangle(p, tris)
    area = signed_areas(layout[tris])
    assert np.all(area > 0) and not degenerate_mask(layout[tris]).any()
    # area distortion against the surface: near 1 everywhere (SLIM spreads the curvature)
    q = p[tris]
    a3 = 0.5 * np.linalg.norm(np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]), axis=1)
    ratio = (area / area.sum()) / (a3 / a3.sum())
    assert np.percentile(np.maximum(ratio, 1 / ratio), 95) < 1.5


def test_what_is_not_a_disc_is_left_alone():
    p, tris, _uv = _sheet(6)
    ring = tris[~np.isin(tris, [3 * 7 + 3]).any(axis=1)]  # a hole in the middle: an annulus
    used = np.unique(ring)
    remap = np.full(len(p), -1)
    remap[used] = np.arange(len(used))
    assert untangle(p[used], remap[ring]) is None


def test_fit_onto_keeps_the_charts_place_size_and_side():
    p, tris, uv = _sheet(6)
    layout = untangle(p, tris)
    for like in (uv * 0.2 + 0.3, (uv * [-1.0, 1.0]) * 0.2 + 0.7):  # as it was, and mirrored
        fitted = fit_onto(layout, tris, like)
        assert np.allclose(fitted.mean(axis=0), like.mean(axis=0))
        assert np.sign(signed_areas(fitted[tris]).sum()) == np.sign(signed_areas(like[tris]).sum())
        assert abs(np.abs(signed_areas(fitted[tris])).sum() / np.abs(signed_areas(like[tris])).sum() - 1) < 0.1


def test_a_chart_bad_in_both_inputs_in_other_ways_is_laid_out_afresh():
    # the source piece collapses two triangles, the target piece folds: the better piece (the
    # source, no fold) would leave the whole map with more degenerate triangles than the target
    p, tris, uv = _sheet()
    tri_values = tris
    count, labels = chart_labels(tri_values)
    edges = boundary_edges(tri_values)
    edge_chart = np.zeros(len(edges), dtype=np.int64)
    source = uv.copy()
    source[3 * 11 + 3] = source[3 * 11 + 2]
    target = uv.copy()
    target[7 * 11 + 6] += (target[7 * 11 + 7] - target[7 * 11 + 6]) * 3.0
    faults = {name: chart_faults(v, tri_values, labels, count, edges, edge_chart)
              for name, v in (("source", source), ("target", target))}
    assert faults["source"].degenerate.sum() == 2 and faults["target"].flipped.sum() > 0
    values = source.copy()
    assert _untangle(values, tri_values, labels, count, edges, edge_chart, faults, p) == 1
    after = chart_faults(values, tri_values, labels, count, edges, edge_chart)
    assert after.flipped.sum() == 0 and after.degenerate.sum() == 0 and after.crossings.sum() == 0
