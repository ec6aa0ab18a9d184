import numpy as np
import pytest

from usdmorph.errors import InputError, TopologyMismatchError
from usdmorph.mesh import check_mesh, check_same_topology, triangulate
from usdmorph.model import MeshData, UVSet


def _mesh(counts, indices, n_points=None, points=None, uv=None):
    counts, indices = np.asarray(counts), np.asarray(indices)
    n = n_points or int(indices.max()) + 1
    pts = np.zeros((n, 3)) if points is None else np.asarray(points, dtype=float)
    uv = uv if uv is not None else UVSet("st", np.zeros((n, 2)), indices.copy(), "vertex")
    return MeshData("a.usda", "/World/M", pts, counts, indices, "rightHanded", "none", uv, None, "Y", 1.0)


def test_triangulate_fans_quads_and_ngons_keeping_the_first_corner():
    tri = triangulate(np.array([3, 4, 5]))
    assert tri.corners.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11]]
    assert tri.face.tolist() == [0, 1, 1, 2, 2, 2]


def test_triangle_count_is_corners_minus_two_per_face():
    counts = np.random.default_rng(0).integers(3, 9, size=200)
    assert len(triangulate(counts).corners) == int((counts - 2).sum())


def test_topology_mismatch_names_both_counts():
    a = _mesh([3, 3], [0, 1, 2, 0, 2, 3])
    b = _mesh([3], [0, 1, 2], n_points=4)
    with pytest.raises(TopologyMismatchError, match=r"source has 4 points and 2 faces, target has 4 points and 1 faces"):
        check_same_topology(a, b)


def test_topology_mismatch_names_the_first_differing_face():
    a = _mesh([3, 3, 3], [0, 1, 2, 0, 2, 3, 1, 2, 3])
    b = _mesh([3, 3, 3], [0, 1, 2, 0, 2, 3, 1, 3, 2])
    with pytest.raises(TopologyMismatchError, match=r"face 2 is \[1, 2, 3\] in the source and \[1, 3, 2\]"):
        check_same_topology(a, b)


def test_same_topology_passes():
    a = _mesh([4], [0, 1, 2, 3])
    check_same_topology(a, _mesh([4], [0, 1, 2, 3]))


@pytest.mark.parametrize(
    "counts,indices,points,message",
    [
        ([2, 3], [0, 1, 0, 1, 2], None, "face 0 with 2 vertices"),
        ([3], [0, 1, 5], np.zeros((3, 3)), r"outside \[0, 3\)"),
        ([3], [0, 1, 2], [[0, 0, 0], [np.nan, 0, 0], [1, 1, 1]], "point 1 is not finite"),
        ([4], [0, 1, 2], np.zeros((3, 3)), "summing to 4 but 3"),
    ],
)
def test_check_mesh_rejects_broken_meshes(counts, indices, points, message):
    pts = np.asarray(points, dtype=float) if points is not None else np.zeros((3, 3))
    uv = UVSet("st", np.zeros((len(pts), 2)), np.zeros(len(indices), dtype=np.int64), "vertex")
    m = MeshData("a.usda", "/World/M", pts, np.asarray(counts), np.asarray(indices), "rightHanded", "none", uv, None, "Y", 1.0)
    with pytest.raises(InputError, match=message):
        check_mesh(m)


def test_check_mesh_rejects_non_finite_uvs():
    uv = UVSet("st", np.array([[0, 0], [np.inf, 0], [1, 1]], dtype=float), np.array([0, 1, 2]), "vertex")
    with pytest.raises(InputError, match="primvars:st value 1 is not finite"):
        check_mesh(_mesh([3], [0, 1, 2], uv=uv))
