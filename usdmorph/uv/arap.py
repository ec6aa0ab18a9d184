"""As-rigid-as-possible interpolation of two UV maps (Alexa, Cohen-Or, Levin 2000; numpy, scipy).

Per triangle the map from its (aligned) source-map shape to its target-map shape is an affine
map A = R(gamma) S, a rotation times a symmetric stretch (polar decomposition). At blend t the
triangle should look like A(t) = R(t gamma) ((1 - t) I + t S) applied to its source shape: the
rotation angle and the stretch are interpolated separately, so no triangle shrinks through a
point the way a linear blend of a rotated triangle does. The triangles cannot all have their
ideal shapes at once, so the vertex positions come from one sparse least-squares solve: find
the st whose per-triangle Jacobians (against the 3D triangle, area-weighted) are closest to the
ideal ones.

Where a triangle is degenerate or folded in one input map, its ideal shape is the other map's
(the interpolation cannot say what "between" a fold means); where it is bad in both, it only
follows its neighbours.
"""

from __future__ import annotations

import numpy as np

from .._kernels import charts as _k
from ..tolerances import TINY
from ..triangles import edge_matrix, inverse_2x2, singular_values_2x2

#: relative weight of the pull towards the linear blend: fixes each chart's translation
REGULARISATION = 1e-9
#: the weight, relative to a good triangle's, of one that is bad in both maps
BAD_WEIGHT = 1e-3


def rest_frames(points: np.ndarray, tri_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each 3D triangle laid flat, isometrically: ((t, 3, 2) corner coords, (t,) area)."""
    p = points[tri_points]
    e1 = p[:, 1] - p[:, 0]
    e2 = p[:, 2] - p[:, 0]
    l1 = np.linalg.norm(e1, axis=1)
    x = e1 / np.where(l1 > 0, l1, 1.0)[:, None]
    e2x = (e2 * x).sum(axis=1)
    e2y = np.linalg.norm(e2 - e2x[:, None] * x, axis=1)
    rest = np.zeros((len(p), 3, 2))
    rest[:, 1, 0] = l1
    rest[:, 2, 0] = e2x
    rest[:, 2, 1] = e2y
    return rest, 0.5 * l1 * e2y


def gradient_basis(rest: np.ndarray, area: np.ndarray) -> np.ndarray:
    """(t, 3, 2) G with J = U^T G the Jacobian of the map rest -> U for corners U (3, 2);
    zero for triangles of no area."""
    inv, _ok = inverse_2x2(edge_matrix(rest))
    inv[area <= 0] = 0.0
    base = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    return base @ inv


def jacobians(tri_st: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """(t, 2, 2) Jacobians of the maps rest -> tri_st."""
    return np.swapaxes(tri_st, 1, 2) @ grad


def unwrap_angles(gamma: np.ndarray, use: np.ndarray, adjacency, labels: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Make per-triangle rotation angles continuous over each chart (a twist of more than
    half a turn must not flip direction halfway), then shift each chart by whole turns so its
    weighted mean angle lies in (-pi, pi]. ``use``: triangles that have an angle."""
    indptr, indices = adjacency
    seeds = np.argsort(-np.where(use, weight, -1.0), kind="stable")  # start at big triangles
    order, parent = _k.breadth_first(indptr, indices, seeds.astype(np.int64), np.ascontiguousarray(use, dtype=np.bool_))
    out = _k.unwrap_along(np.asarray(gamma, dtype=np.float64), order, parent)
    count = int(labels.max(initial=-1)) + 1
    w = np.where(use, weight, 0.0)
    wsum = np.bincount(labels, weights=w, minlength=count)
    mean = np.bincount(labels, weights=w * out, minlength=count) / np.where(wsum > 0, wsum, 1.0)
    turns = np.round(mean / (2.0 * np.pi))
    return out - 2.0 * np.pi * turns[labels]


#: a triangle stretched more than this against its 3D shape (s1 / s2), or scaled more than
#: this against its chart's typical triangle, is taken as broken in that map, not as a shape
#: to interpolate towards (a quad whose corners an exporter took from two different charts)
MAX_ANISOTROPY = 25.0
MAX_SCALE_RATIO = 10.0


def plausible(jac: np.ndarray, labels: np.ndarray, count: int, weight: np.ndarray) -> np.ndarray:
    """(t,) bool: triangles whose Jacobian (rest -> map) is no outlier of its chart."""
    sv = singular_values_2x2(jac)
    s1, s2 = sv[:, 0], sv[:, 1]
    scale = np.sqrt(np.maximum(s1 * s2, 0.0))
    ok = (s2 > 0) & (s1 <= MAX_ANISOTROPY * np.maximum(s2, TINY))
    # the chart's typical scale: the weighted median is costly per chart, the weighted mean
    # of log scale over its plausible-looking triangles does as well for outliers this large
    logs = np.log(np.where(scale > 0, scale, 1.0))
    w = np.where(ok, weight, 0.0)
    wsum = np.bincount(labels, weights=w, minlength=count)
    mean = np.bincount(labels, weights=w * logs, minlength=count) / np.where(wsum > 0, wsum, 1.0)
    return ok & (np.abs(logs - mean[labels]) <= np.log(MAX_SCALE_RATIO))


def ideal_jacobians(j_src: np.ndarray, j_tgt: np.ndarray, good_src: np.ndarray, good_tgt: np.ndarray,
                    blend: float, unwrap=None) -> np.ndarray:
    """(t, 2, 2): the Jacobian each triangle should have at ``blend`` (module docstring).
    ``unwrap(gamma, both)`` makes the rotation angles continuous (``unwrap_angles``)."""
    out = (1.0 - blend) * j_src + blend * j_tgt
    both = good_src & good_tgt
    if np.any(both):
        a = j_tgt[both] @ inverse_2x2(j_src[both])[0]  # source shape -> target shape
        gamma = np.arctan2(a[:, 1, 0] - a[:, 0, 1], a[:, 0, 0] + a[:, 1, 1])
        if unwrap is not None:
            full = np.zeros(len(both))
            full[both] = gamma
            gamma = unwrap(full, both)[both]
        c, s = np.cos(gamma), np.sin(gamma)
        # S = R(gamma)^T A, symmetric positive definite for det A > 0
        stretch = np.empty_like(a)
        stretch[:, 0, 0] = c * a[:, 0, 0] + s * a[:, 1, 0]
        stretch[:, 0, 1] = c * a[:, 0, 1] + s * a[:, 1, 1]
        stretch[:, 1, 0] = -s * a[:, 0, 0] + c * a[:, 1, 0]
        stretch[:, 1, 1] = -s * a[:, 0, 1] + c * a[:, 1, 1]
        mid = blend * stretch
        mid[:, 0, 0] += 1.0 - blend
        mid[:, 1, 1] += 1.0 - blend
        ct, st = np.cos(blend * gamma), np.sin(blend * gamma)
        rot = np.stack([np.stack([ct, -st], axis=1), np.stack([st, ct], axis=1)], axis=1)
        out[both] = rot @ mid @ j_src[both]
    only_src = good_src & ~good_tgt
    only_tgt = good_tgt & ~good_src
    out[only_src] = j_src[only_src]
    out[only_tgt] = j_tgt[only_tgt]
    return out


def _rotation_of(m: np.ndarray) -> np.ndarray:
    """(t, 2, 2) the rotation of each 2x2 map's polar decomposition (det > 0 assumed)."""
    gamma = np.arctan2(m[:, 1, 0] - m[:, 0, 1], m[:, 0, 0] + m[:, 1, 1])
    c, s = np.cos(gamma), np.sin(gamma)
    return np.stack([np.stack([c, -s], axis=1), np.stack([s, c], axis=1)], axis=1)


def turned_like(turn: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """(t, 2, 2): the stretch of ``shape`` with the rotation of ``turn`` (polar decompositions)."""
    r_shape = _rotation_of(shape)
    stretch = np.swapaxes(r_shape, 1, 2) @ shape  # R^T J
    return _rotation_of(turn) @ stretch


def solve(tri_values: np.ndarray, count: int, grad: np.ndarray, weight: np.ndarray, ideal: np.ndarray,
          start: np.ndarray) -> np.ndarray:
    """(count, 2) st minimising sum weight * |U^T G - ideal|^2, plus a vanishing pull to
    ``start`` (count, 2) that fixes each chart's position."""
    from scipy.sparse import coo_matrix, identity
    from scipy.sparse.linalg import splu

    w = np.asarray(weight, dtype=np.float64)
    weighted = grad * w[:, None, None]
    local = weighted @ np.swapaxes(grad, 1, 2)  # (t, 3, 3)
    rows = np.repeat(tri_values, 3, axis=1).reshape(-1)
    cols = np.tile(tri_values, (1, 3)).reshape(-1)
    lap = coo_matrix((local.reshape(-1), (rows, cols)), shape=(count, count)).tocsc()
    rhs_local = weighted @ np.swapaxes(ideal, 1, 2)  # (t, 3, 2): G (w ideal row c)
    flat = tri_values.reshape(-1)
    rhs = np.stack([np.bincount(flat, weights=rhs_local[..., c].reshape(-1), minlength=count) for c in (0, 1)], axis=1)
    diag = lap.diagonal()
    eps = REGULARISATION * (float(diag[diag > 0].mean()) if np.any(diag > 0) else 1.0)
    system = (lap + eps * identity(count, format="csc")).tocsc()
    rhs += eps * start
    # symmetric positive definite: a symmetric ordering and diagonal pivots factor it fastest
    factor = splu(system, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
    return factor.solve(rhs)
