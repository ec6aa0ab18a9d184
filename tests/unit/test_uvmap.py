import numpy as np
import pytest
from builders import grid_mesh, similarity
from hypothesis import given, settings
from hypothesis import strategies as st

from usdmorph.mesh import triangulate
from usdmorph.model import UVSet
from usdmorph.triangles import count_orientation, signed_areas
from usdmorph.uv.rotate import build_shared_uv, estimate_rotation, fit_unit_square


def _pair(angle, scale=0.7, mirror=False, n=6, src_angle=0.0):
    _p, counts, indices, base = grid_mesh(n, n, quads=True)
    tris = triangulate(counts)
    su = similarity(base, src_angle, 0.8)
    tu = similarity(base, src_angle + angle, scale, mirror=mirror)
    s = UVSet("st", su, indices.copy(), "vertex")
    t = UVSet("st", tu, indices.copy(), "vertex")
    return s, t, tris


@pytest.mark.parametrize("angle", [0.0, 30.0, 89.0, 91.0, 135.0, 179.0, -100.0, -179.5, 180.0])
def test_rotate_recovers_a_known_rotation(angle):
    s, t, tris = _pair(angle)
    shared = build_shared_uv(s, t, tris)
    got = (shared.rotation_degrees - angle + 180.0) % 360.0 - 180.0
    assert abs(got) < 1e-6, shared.rotation_degrees


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.floats(-180, 180), st.floats(-180, 180), st.floats(0.2, 1.2))
def test_rotation_is_recovered_for_any_angle_scale_and_offset(src_angle, angle, scale):
    s, t, tris = _pair(angle, scale=scale, src_angle=src_angle)
    theta = np.degrees(estimate_rotation(s.corners()[tris.corners], t.corners()[tris.corners]))
    assert abs((theta - angle + 180.0) % 360.0 - 180.0) < 1e-6


def test_the_thesis_arccos_would_lose_the_sign():
    # a -90 degree rotation must come out as -90, not +90
    s, t, tris = _pair(-90.0)
    assert build_shared_uv(s, t, tris).rotation_degrees == pytest.approx(-90.0, abs=1e-6)


def test_shared_map_is_the_blend_of_the_rotated_source_and_the_target():
    s, t, tris = _pair(120.0, scale=0.5)
    theta = np.radians(120.0)
    c, si = np.cos(theta), np.sin(theta)
    rotated = (s.values - 0.5) @ np.array([[c, -si], [si, c]]).T + 0.5
    for blend in (0.0, 0.3, 1.0):
        shared = build_shared_uv(s, t, tris, blend=blend)
        # both inputs are similar: the shared map is then similar to them and never flips
        assert shared.flipped == 0 and shared.degenerate == 0
        expected = (1 - blend) * rotated + blend * t.values  # eq. 3.9, before the fit
        assert np.allclose((shared.values - np.array(shared.fit_offset)) / shared.fit_scale, expected, atol=1e-9)


def test_corners_sharing_a_uv_in_both_maps_share_one_in_the_shared_map():
    s, t, tris = _pair(45.0)
    fv_s = UVSet("st", s.values, s.corner_index, "faceVarying")
    shared = build_shared_uv(fv_s, t, tris)
    assert len(shared.values) == len(s.values)
    assert shared.interpolation == "faceVarying"
    # a seam in one map only splits the shared map too
    cut = t.corner_index.copy()
    k = int(np.nonzero(cut == 8)[0][0])  # a corner of an interior point, shared by 4 quads
    t_vals = np.vstack([t.values, t.values[8]])
    cut[k] = len(t.values)
    shared2 = build_shared_uv(fv_s, UVSet("st", t_vals, cut, "faceVarying"), tris)
    assert len(shared2.values) == len(s.values) + 1


def test_vertex_maps_give_a_vertex_shared_map_in_point_order():
    s, t, tris = _pair(10.0)
    shared = build_shared_uv(s, t, tris)
    assert shared.interpolation == "vertex"
    assert np.array_equal(shared.corner_index, s.corner_index)


def test_shared_map_is_fitted_into_the_unit_square():
    s, t, tris = _pair(45.0, scale=1.3)
    shared = build_shared_uv(s, t, tris)
    assert shared.values.min() >= 0.0 and shared.values.max() <= 1.0
    assert shared.fit_scale < 1.0


def test_fit_keeps_maps_already_inside():
    v = np.array([[0.1, 0.2], [0.9, 0.8]])
    out, scale, off = fit_unit_square(v, 0.01)
    assert scale == 1.0 and np.array_equal(out, v)


def test_a_uniformly_mirrored_map_is_not_a_fold():
    s, t, tris = _pair(0.0, mirror=True)
    shared = build_shared_uv(s, t, tris, blend=0.8)
    assert shared.flipped == 0 and shared.degenerate == 0


def test_folded_triangles_of_an_input_are_counted():
    s, t, tris = _pair(30.0)
    vals = t.values.copy()
    vals[8] += (vals[16] - vals[8]) * 2.5  # push an interior vertex across its neighbours
    shared = build_shared_uv(s, UVSet("st", vals, t.corner_index, "vertex"), tris, blend=1.0)
    assert shared.flipped >= 2


def test_count_orientation_counts_the_minority():
    tri = np.array([[[0, 0], [1, 0], [0, 1]]] * 5 + [[[0, 0], [0, 1], [1, 0]]] * 2 + [[[0, 0], [1, 1], [2, 2]]], dtype=float)
    assert count_orientation(tri) == (2, 1)
    assert signed_areas(tri[:1])[0] == pytest.approx(0.5)


def test_a_mirrored_island_is_not_a_fold_but_a_turned_triangle_inside_one_is():
    ccw = [[0, 0], [1, 0], [0, 1]]
    cw = [[0, 0], [0, 1], [1, 0]]
    # island A: 3 ccw triangles sharing value 0; island B (mirrored): 2 cw triangles sharing value 10
    tri = np.array([ccw, ccw, ccw, cw, cw], dtype=float)
    values = np.array([[0, 1, 2], [0, 3, 4], [0, 5, 6], [10, 11, 12], [10, 13, 14]])
    assert count_orientation(tri, values) == (0, 0)
    assert count_orientation(tri) == (2, 0)  # as one island, the mirrored pair is the minority
    tri[1] = cw  # turned over inside island A
    assert count_orientation(tri, values) == (1, 0)


def test_float32_noise_on_a_collapsed_triangle_is_degenerate_not_flipped():
    tri = np.array([[[0, 0], [1, 0], [0, 1]], [[0.2, 0.2], [0.4, 0.4 + 1e-8], [0.6, 0.6]]], dtype=float)
    assert count_orientation(tri) == (0, 1)
