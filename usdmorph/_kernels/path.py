"""The shape path's per-face loops: rotation branches walked over the faces, each face's
J(t) = R(t) S(t), and the lerped edges scattered into the solve's right-hand side
(``src/path.cpp``; ``shape/path.py`` is the face; points (n, 3) float64, faces (t, 3) int64)."""

from __future__ import annotations

from ..tolerances import PATH_LENGTH_FLOOR, PATH_PLANE_FLOOR, PATH_TURN_FLOOR
from . import _c, _native, thread_count


def walk_branches(order, parent, rotvec, axis, out):
    """In breadth-first order (``charts.breadth_first``: each face after its ``parent``, -1 for
    a root, which keeps its own): each face's rotation vector r + 2 pi k r/|r|, k in -2..2,
    nearest its parent's chosen one, into ``out`` (t, 3)."""
    _native.walk_branches(_c(order), _c(parent), _c(rotvec), _c(axis), out)


def scatter_lerped_edges(jac, edges, len0, len1, t, tail, head, weight, out):
    """out[head] += w e and out[tail] -= w e for every face's three edges, where e is the edge
    J e_src (``jac`` (t, 3, 3), ``edges`` (t, 3, 3)) given the length on the straight path
    between the ends' (``len0``, ``len1`` (t, 3)): the triangle of those lengths, turned in the
    plane of J e_src to fit it best (2D Procrustes about the centroids). A face whose J e_src
    has no plane (or whose lengths vanish) keeps J e_src."""
    _native.scatter_lerped_edges(_c(jac), _c(edges), _c(len0), _c(len1), float(t), _c(tail), _c(head), _c(weight), out,
                                 PATH_LENGTH_FLOOR,
                                 PATH_PLANE_FLOOR)


def face_jacobians(rotvec, axes, log_sigma, t, out):
    """Per face into ``out`` (t, 3, 3): R(t) by Rodrigues' formula from t * rotvec, S(t) =
    V diag(exp(t log sigma)) V^T (``axes`` V (t, 3, 3), ``log_sigma`` (t, 3)), J = R S."""
    _native.face_jacobians(thread_count(), _c(rotvec), _c(axes), _c(log_sigma), float(t), out, PATH_TURN_FLOOR)
