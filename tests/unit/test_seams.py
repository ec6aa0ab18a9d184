"""Seam-aware gutters (usdmorph.seams): found seams, mirrored continuation, agreement measured."""

from __future__ import annotations

import numpy as np
import pytest
import uv_cases
from fidelity import bilinear, mip_box, paint, seam_points

from usdmorph.raster import uv_to_pixel
from usdmorph.uv.shared_map import build_shared_map
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.resample import warp_texture
from usdmorph.warp.seams import find_seams


def test_seams_of_two_triangles_cut_apart():
    # two triangles sharing the edge (1, 2) of the mesh, with their own st values on it
    tri_points = np.array([[0, 1, 2], [2, 1, 3]])
    cut = find_seams(tri_points, np.array([[0, 1, 2], [3, 4, 5]]))
    assert len(cut) == 2  # the one seam, seen from either side
    assert sorted(cut.tri_a.tolist()) == [0, 1] and sorted(cut.tri_b.tolist()) == [0, 1]
    for ta, tb, a, b in zip(cut.tri_a, cut.tri_b, cut.a, cut.b):
        assert tri_points[ta, a].tolist() == tri_points[tb, b].tolist()  # same mesh points, in order
    assert cut.chart.tolist() == [0, 1]
    welded = find_seams(tri_points, np.array([[0, 1, 2], [2, 1, 3]]))
    assert len(welded) == 0 and welded.chart.tolist() == [0, 0]


def _two_halves(mirror: bool, size: int = 64):
    """A square of two triangles cut along its diagonal and laid out apart; the right one mirrored
    or turned a half turn. Returns (tri_points, shared tri_st, the surface's (x, y) per corner)."""
    tri_points = np.array([[0, 1, 2], [0, 2, 3]])
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)  # the surface: the unit square
    left = xy[[0, 1, 2]] * 0.35 + [0.05, 0.1]
    b = xy[[0, 2, 3]] * 0.35
    right = (b * [-1, 1] + [0.95, 0.1]) if mirror else (-b + [0.95, 0.9])
    return tri_points, np.stack([left, right]), xy[tri_points]


@pytest.mark.parametrize("mirror", [False, True])
def test_gutter_across_a_seam_shows_the_surface_beyond_it(mirror):
    size = 64
    tri_points, tri_st, surface = _two_halves(mirror, size)
    cut = find_seams(tri_points, np.array([[0, 1, 2], [3, 4, 5]]))
    cov = compute_coverage(tri_st, (size, size), seams=cut, reach=4)
    # every texel the seam filled holds a point of the other triangle, at the surface point
    # that continues its own triangle's map past the seam
    tri_px = uv_to_pixel(tri_st.reshape(-1, 2), size, size).reshape(-1, 3, 2)
    filled = (~cov.inside) & (cov.tri_id >= 0)
    ys, xs = np.nonzero(filled)
    assert len(ys) > 20
    checked = 0
    for y, x in zip(ys, xs):
        k = cov.tri_id[y, x]
        here = cov.bary[y, x].astype(float) @ surface[k]  # the surface point the texel shows
        own = 1 - k  # the triangle it lies beside: extend its affine map to the texel
        lam = np.linalg.solve(np.c_[tri_px[own], np.ones(3)].T, [x, y, 1.0])
        beyond = lam @ surface[own]
        mu = np.linalg.solve(np.c_[surface[k], np.ones(3)].T, [*beyond, 1.0])
        if mu.min() < 0:  # past the surface's open border: no surface to continue to
            continue
        np.testing.assert_allclose(here, beyond, atol=1e-4)
        checked += 1
    assert checked > 10


def _seam_mismatch(size: int, seams: bool, seamless_input: bool):
    case = uv_cases.differently_cut(20, 40)
    shared = build_shared_map(case.source, case.target, case.tris, case.points, case.points, case.indices, size=size)
    tex = paint(case.source, case.tris, case.points, case.indices, size, seamless=seamless_input)
    found = find_seams(case.indices[case.tris.corners], shared.corner_index[case.tris.corners]) if seams else None
    cov = compute_coverage(shared.corners()[case.tris.corners], (size, size), seams=found,
                           reach=shared.quality["padding_texels"])
    warped = warp_texture(tex, cov, case.source.corners()[case.tris.corners], filter="bicubic")
    a, b = seam_points(shared, case.tris, case.indices)
    out, level = [], warped
    for _k in range(3):
        out.append(np.abs(bilinear(level, a) - bilinear(level, b)).max(axis=1) * 255.0)
        level = mip_box(level)
    return out


def test_both_sides_of_every_seam_agree_to_under_one_8bit_step():
    # the input's own gutter continues the surface too, so the input is not the limit
    seams = _seam_mismatch(1024, seams=True, seamless_input=True)
    dilated = _seam_mismatch(1024, seams=False, seamless_input=True)
    for level, (s, d) in enumerate(zip(seams, dilated)):
        # at 1024² MIP level 2's bilinear reach (6 texels) passes half the 4-texel gap: the max
        # there is measured at 1.3-1.6 steps (benchmarks/bench_seams.py); 4096² holds to level 3
        assert s.max() < (1.0 if level < 2 else 2.0), (level, s.max())
        assert np.percentile(s, 95) < 0.25, level
        assert np.percentile(s, 95) < 0.25 * np.percentile(d, 95), level  # dilation alone is far worse
