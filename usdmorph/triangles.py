"""Triangle helpers every room uses: signed areas, edge matrices and their 2x2 inverses, the
one test for a degenerate triangle, orientation counts, and UV islands. Signed areas and the
degenerate test run tens of times on every triangle of a shared map: for (t, 3, 2) float64
triangles they are compiled loops (``_kernels/triangles.py``; the same bits as the numpy
expressions, tested), numpy otherwise.

Triangles are (t, 3, 2) arrays of corner positions (st or pixels); a UV map's triangles also
come as (t, 3) value indices (``tri_values``), which say which corners share a UV value;
``weld`` makes those of a map written per corner share where they are equal.
"""

from __future__ import annotations

import numpy as np

from ._kernels import triangles as _k
from .model import UVSet
from .tolerances import DEGENERATE_AREA, FLOAT32_UV_NOISE


def _compiled(tri_st) -> bool:
    return isinstance(tri_st, np.ndarray) and tri_st.dtype == np.float64 and tri_st.ndim == 3 and tri_st.shape[1:] == (3, 2)


def signed_areas(tri_st: np.ndarray) -> np.ndarray:
    """(t, 3, 2) -> (t,) signed areas, positive for counter-clockwise corners in st."""
    if _compiled(tri_st):
        return _k.signed_areas(np.ascontiguousarray(tri_st))
    return _signed_areas_numpy(tri_st)


def _signed_areas_numpy(tri_st: np.ndarray) -> np.ndarray:
    a = tri_st[:, 1] - tri_st[:, 0]
    b = tri_st[:, 2] - tri_st[:, 0]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def edge_matrix(tri: np.ndarray) -> np.ndarray:
    """(t, 3, 2) triangles -> (t, 2, 2) with the edges corner0->1 and corner0->2 as columns."""
    return np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]], axis=2)


def inverse_2x2(m: np.ndarray, tol: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(t, 2, 2) -> (inverses, (t,) ok); zero where |det| <= ``tol`` (not invertible)."""
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    ok = np.abs(det) > tol
    safe = np.where(ok, det, 1.0)
    inv = np.empty_like(m, dtype=np.float64)
    inv[:, 0, 0] = m[:, 1, 1] / safe
    inv[:, 0, 1] = -m[:, 0, 1] / safe
    inv[:, 1, 0] = -m[:, 1, 0] / safe
    inv[:, 1, 1] = m[:, 0, 0] / safe
    inv[~ok] = 0.0
    return inv, ok


def singular_values_2x2(m: np.ndarray) -> np.ndarray:
    """(t, 2) the singular values of each 2x2 matrix, largest first, in closed form (as
    ``np.linalg.svd(m, compute_uv=False)``, ten times faster): with E = (a + d)/2,
    F = (a - d)/2, G = (c + b)/2, H = (c - b)/2, they are |q| + |r| and ||q| - |r|| for
    q = (E, H), r = (F, G)."""
    a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
    q = np.hypot(0.5 * (a + d), 0.5 * (c - b))
    r = np.hypot(0.5 * (a - d), 0.5 * (c + b))
    return np.stack([q + r, np.abs(q - r)], axis=1)


def islands(tri_values: np.ndarray) -> tuple[int, np.ndarray]:
    """UV islands: triangles joined through shared UV values.

    tri_values : (t, 3) int, the UV value index of each triangle corner.
    Returns (count, (t,) island label of each triangle).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t = len(tri_values)
    if t == 0:
        return 0, np.zeros(0, dtype=np.int64)
    rows = np.repeat(np.arange(t), 3)
    cols = t + tri_values.reshape(-1)
    n = t + int(tri_values.max()) + 1
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n, n))
    _count, labels = connected_components(graph, directed=False)
    tri_labels = labels[:t]
    uniq, tri_labels = np.unique(tri_labels, return_inverse=True)
    return len(uniq), tri_labels.reshape(-1)


def count_orientation(tri_st: np.ndarray, tri_values: np.ndarray | None = None) -> tuple[int, int]:
    """(flipped, degenerate) triangle counts of a map; see :func:`_orientation`."""
    flipped, degenerate = _orientation(tri_st, tri_values)
    return int(flipped.sum()), int(degenerate.sum())


def flipped_mask(tri_st: np.ndarray, tri_values: np.ndarray | None = None) -> np.ndarray:
    """(t,) bool: the triangles :func:`count_orientation` counts as flipped."""
    return _orientation(tri_st, tri_values)[0]


def _orientation(tri_st: np.ndarray, tri_values: np.ndarray | None):
    """(flipped, degenerate) triangles of a map.

    Degenerate: see :func:`degenerate_mask`. Flipped: opposite in sign to the area-weighted
    orientation of the triangle's island (``tri_values`` gives the UV value of each corner;
    without it, the whole map is one island). A mirrored island is not a fold; a triangle
    turned over inside its island is.
    """
    areas = signed_areas(tri_st)
    degenerate = degenerate_mask(tri_st)
    if tri_values is None:
        labels = np.zeros(len(areas), dtype=np.int64)
    else:
        _n, labels = islands(tri_values)
    weight = np.where(degenerate, 0.0, areas)
    dominant = np.sign(np.bincount(labels, weights=weight, minlength=int(labels.max(initial=0)) + 1))
    dominant[dominant == 0] = 1.0
    flipped = (~degenerate) & (np.sign(areas) != dominant[labels])
    return flipped, degenerate


def degenerate_mask(tri_st: np.ndarray) -> np.ndarray:
    """(t,) bool: triangles with no reliable orientation.

    Twice the area at most ``DEGENERATE_AREA`` of the longest edge squared plus two float32
    ulps (``FLOAT32_UV_NOISE``, at 1.0) times the longest edge: UVs stored as float32 carry that
    much noise, so a smaller area has no reliable sign."""
    if _compiled(tri_st):
        return _k.degenerate(np.ascontiguousarray(tri_st), DEGENERATE_AREA, FLOAT32_UV_NOISE)
    return _degenerate_numpy(tri_st)


def _degenerate_numpy(tri_st: np.ndarray) -> np.ndarray:
    a = tri_st[:, 1] - tri_st[:, 0]
    b = tri_st[:, 2] - tri_st[:, 0]
    c = b - a
    twice_area = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    longest2 = np.maximum(np.maximum(np.einsum("ij,ij->i", a, a), np.einsum("ij,ij->i", b, b)), np.einsum("ij,ij->i", c, c))
    return twice_area <= DEGENERATE_AREA * longest2 + FLOAT32_UV_NOISE * np.sqrt(longest2)


def weld(uv: UVSet, face_indices: np.ndarray) -> UVSet:
    """The same map with one value per (mesh point, st): corners of one point whose st are
    equal share a value even where the file gives them separate ones (exporters often write
    one value per face corner). Only where a point has two different st is there a seam."""
    if uv.interpolation == "vertex" or len(uv.corner_index) == 0:
        return uv
    st = np.ascontiguousarray(uv.values[uv.corner_index], dtype=np.float64)
    points = np.ascontiguousarray(face_indices, dtype=np.int64)
    if len(points) == len(st) and points.min() >= 0 and np.all(np.isfinite(st)):
        values, corner_index = _k.weld(points, st)
        return UVSet(uv.name, values, corner_index, uv.interpolation)
    return _weld_numpy(uv, st, face_indices)


def _weld_numpy(uv: UVSet, st: np.ndarray, face_indices: np.ndarray) -> UVSet:
    order = np.lexsort((st[:, 1], st[:, 0], face_indices))
    key = np.column_stack([face_indices[order], st[order]])
    fresh = np.ones(len(order), dtype=bool)
    fresh[1:] = np.any(key[1:] != key[:-1], axis=1)
    group = np.cumsum(fresh) - 1
    corner_index = np.empty(len(order), dtype=np.int64)
    corner_index[order] = group
    return UVSet(uv.name, st[order][fresh], corner_index, uv.interpolation)
