"""The non-rigid fit of the (aligned) source onto the target, then every vertex projected.

1. A thin-plate spline on the landmarks' displacements (four or more landmarks).
2. A proxy of the source: its vertices clustered on a grid (and by the side they face, so the
   two sides of a thin part stay apart), the clusters joined where mesh edges join them.
3. Non-rigid ICP on the proxy (Amberg, Romdhani and Vetter 2007, "Optimal step nonrigid ICP
   algorithms for surface registration"): an affine transform per node, a stiffness term on
   the differences of neighbours' transforms annealed from stiff to soft, closest points on
   the target as the data (rejected where far, where the normals disagree, on the target's
   boundary), landmarks as heavy constraints, and a pull from target samples onto their
   nearest node so no part of the target is left uncovered.
4. Every source vertex moved by the blend of its nearby nodes' transforms, then projected
   onto the target: (triangle, barycentrics) there.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import RBFInterpolator
from scipy.sparse.linalg import splu
from scipy.spatial import cKDTree

from ..mesh import by_corner, triangle_edges
from ..tolerances import TINY
from .regions import ANY
from .regions import closest as regions_closest
from .surface import Surface

#: proxy nodes the fit solves for (a source with fewer vertices uses each)
PROXY_NODES = 2500
#: stiffness weights from stiff to soft (the coordinates are scaled to a unit diagonal)
STIFFNESS = (50.0, 20.0, 8.0, 3.0)
#: solves at most per stiffness, and the change (share of the diagonal) that ends them early
STEPS = 4
CONVERGED = 5e-4
#: weight of a landmark against one closest-point pair, and of the target's pull per sample
LANDMARK_WEIGHT = 30.0
PULL_WEIGHT = 0.5
#: closest points farther than this share of the diagonal (at the stiffest, falling to the
#: last at the softest) or whose normals turn more than ``NORMAL_DOT`` apart are rejected
REJECT_FAR = (0.3, 0.1)
NORMAL_DOT = 0.0
#: the annealing stops once the proxy lies this close to the target (mean, share of the
#: diagonal) with at most this share of its closest points rejected
FITTED_DISTANCE = 0.002
FITTED_REJECTED = 0.02
#: the homogeneous coordinate's weight in the stiffness (Amberg's gamma)
GAMMA = 1.0
#: nodes blended per vertex, and the blend's radius in proxy cells
SPREAD_NODES = 6
SPREAD_RADIUS = 1.5


def thin_plate(points: np.ndarray, at: np.ndarray, to: np.ndarray) -> np.ndarray:
    """``points`` moved by the thin-plate spline that takes ``at`` onto ``to`` (four or more
    landmarks spanning space; else the mean displacement)."""
    if len(at) == 0:
        return points
    d = to - at
    spread = np.linalg.svd(at - at.mean(axis=0), compute_uv=False) if len(at) >= 4 else np.zeros(3)
    if len(at) < 4 or spread[2] <= 1e-6 * max(spread[0], TINY):
        return points + d.mean(axis=0)
    return points + RBFInterpolator(at, d, kernel="thin_plate_spline", degree=1)(points)


def proxy(points: np.ndarray, normals: np.ndarray, tris: np.ndarray, count: int, regions: np.ndarray | None = None):
    """(labels (n,), node positions (N, 3), node normals (N, 3), edges (E, 2), cell size);
    ``regions`` (n,): each vertex's region, which a cluster does not cross."""
    n = len(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    p = points[np.unique(tris)]
    area = 0.5 * np.linalg.norm(np.cross(points[tris[:, 1]] - points[tris[:, 0]],
                                         points[tris[:, 2]] - points[tris[:, 0]]), axis=1).sum()
    cell = float(np.sqrt(max(area, TINY) / max(count, 1))) if n > count else 0.0
    if cell <= 0 or len(p) <= count:
        labels = np.arange(n)
        cell = float(np.sqrt(max(area, TINY) / max(n, 1)))
    else:
        grid = np.floor((points - lo) / cell).astype(np.int64)
        side = np.argmax(np.abs(normals), axis=1) * 2 + (normals[np.arange(n), np.argmax(np.abs(normals), axis=1)] < 0)
        dims = np.floor((hi - lo) / cell).astype(np.int64) + 1
        key = ((grid[:, 0] * dims[1] + grid[:, 1]) * dims[2] + grid[:, 2]) * 6 + side
        if regions is not None:
            key = np.stack([key, regions], axis=1)
        _u, labels = np.unique(key, axis=0 if regions is not None else None, return_inverse=True)
        labels = labels.ravel()
    count = int(labels.max()) + 1
    size = np.bincount(labels, minlength=count).astype(np.float64)
    nodes = np.stack([np.bincount(labels, points[:, k], count) for k in range(3)], axis=1) / size[:, None]
    nn = np.stack([np.bincount(labels, normals[:, k], count) for k in range(3)], axis=1)
    nn /= np.maximum(np.linalg.norm(nn, axis=1), TINY)[:, None]
    le = labels[by_corner(triangle_edges(tris))]
    le = le[le[:, 0] != le[:, 1]]
    le = np.unique(np.sort(le, axis=1), axis=0)
    return labels, nodes, nn, le, cell


def _spread_weights(points: np.ndarray, normals: np.ndarray, labels: np.ndarray, nodes: np.ndarray,
                    node_normals: np.ndarray, cell: float):
    """(index (n, K), weight (n, K)) of the nodes each point blends: its own cluster's and its
    nearest others facing its way, Gaussian in distance."""
    k = min(SPREAD_NODES, len(nodes))
    dist, idx = cKDTree(nodes).query(points, k=k)
    dist, idx = dist.reshape(len(points), k), idx.reshape(len(points), k)
    sigma = SPREAD_RADIUS * max(cell, TINY)
    w = np.exp(-0.5 * (dist / sigma) ** 2)
    facing = np.einsum("nkd,nd->nk", node_normals[idx], normals) > NORMAL_DOT
    w = np.where(facing, w, 0.0)
    if labels is not None:
        own = idx == labels[:, None]
        w = np.where(own, np.maximum(w, 1.0), w)
        missing = ~own.any(axis=1)
        if missing.any():  # the own node first, by force
            idx[missing, -1] = labels[missing]
            w[missing, -1] = 1.0
    w = np.where(w.sum(axis=1, keepdims=True) > 0, w, np.eye(1, k)[0])
    return idx, w / w.sum(axis=1, keepdims=True)


def _nearest_node(at: np.ndarray, samples: np.ndarray, node_region, sample_region) -> np.ndarray:
    """(m,) the node nearest each target sample (among the nodes of the sample's region's pair,
    where there are regions and that pair has nodes)."""
    if node_region is None:
        return cKDTree(at).query(samples)[1]
    out = np.empty(len(samples), dtype=np.int64)
    for label in np.unique(sample_region):
        mine = sample_region == label
        own = np.nonzero(node_region == label)[0] if label != ANY else np.zeros(0, np.int64)
        if len(own) == 0:
            out[mine] = cKDTree(at).query(samples[mine])[1]
        else:
            out[mine] = own[cKDTree(at[own]).query(samples[mine])[1]]
    return out


def _rows(points: np.ndarray, idx: np.ndarray, w: np.ndarray, nodes: int) -> sp.csr_matrix:
    """Rows r with r @ X = the points moved by the blend of their nodes' transforms."""
    m, k = idx.shape
    homo = np.concatenate([points, np.ones((m, 1))], axis=1)
    cols = (idx[:, :, None] * 4 + np.arange(4)).reshape(m, -1)
    vals = (w[:, :, None] * homo[:, None, :]).reshape(m, -1)
    return sp.csr_matrix((vals.ravel(), (np.repeat(np.arange(m), 4 * k), cols.ravel())), shape=(m, 4 * nodes))


def _normals_after(x: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Node normals through each node's linear part (the cofactor matrix)."""
    lin = np.transpose(x.reshape(-1, 4, 3)[:, :3, :], (0, 2, 1))  # (N, 3, 3): v -> lin @ v
    cof = np.stack([np.cross(lin[:, :, 1], lin[:, :, 2]), np.cross(lin[:, :, 2], lin[:, :, 0]),
                    np.cross(lin[:, :, 0], lin[:, :, 1])], axis=2)
    out = np.einsum("nij,nj->ni", cof, normals)
    return out / np.maximum(np.linalg.norm(out, axis=1), TINY)[:, None]


def nonrigid(source: Surface, aligned: np.ndarray, target: Surface, landmarks: tuple | None = None,
             progress=None, regions=None) -> tuple[np.ndarray, dict]:
    """Fit the proxy of ``aligned`` (the source's points after the similarity and the spline)
    onto ``target``; ``landmarks``: (source triangles (m,), barycentrics (m, 3), target
    points (m, 3)); ``regions`` (``regions.Regions``): each node looks only at its part's
    namesake, each target sample pulls only nodes of the part that goes onto its own. Returns
    (the fitted points (n, 3), the solve's figures)."""
    centre, size = target.points.mean(axis=0), max(target.diagonal, TINY)  # a unit diagonal for the weights
    pts = (aligned - centre) / size
    tgt = Surface((target.points - centre) / size, target.tris)
    moved_source = Surface(pts, source.tris)
    vnorm = moved_source.vertex_normals()
    v_region = regions.vertex_labels(source.tris, len(pts)) if regions is not None else None
    labels, nodes, node_n, edges, cell = proxy(pts, vnorm, source.tris, PROXY_NODES, v_region)
    n_nodes = len(nodes)
    node_region = None
    if regions is not None:
        node_region = np.zeros(n_nodes, dtype=np.int64)
        node_region[labels] = v_region
    cache: dict = {}

    def on_target(at):
        if regions is None:
            return tgt.closest(at)
        return regions_closest(tgt, at, node_region, regions.target, cache)

    x = np.tile(np.vstack([np.eye(3), np.zeros((1, 3))]), (n_nodes, 1))  # (4N, 3) the identity per node
    d = _rows(nodes, np.arange(n_nodes)[:, None], np.ones((n_nodes, 1)), n_nodes)
    inc = sp.csr_matrix((np.concatenate([np.ones(len(edges)), -np.ones(len(edges))]),
                         (np.tile(np.arange(len(edges)), 2), np.concatenate([edges[:, 0], edges[:, 1]]))),
                        shape=(len(edges), n_nodes))
    stiff = sp.kron(inc, sp.diags([1.0, 1.0, 1.0, GAMMA])).tocsr()
    lm_rows = None
    if landmarks is not None and len(landmarks[0]):
        lm_tri, lm_bary, lm_to = landmarks
        lm_pts = moved_source.at(lm_tri, lm_bary)
        lm_idx, lm_w = _spread_weights(lm_pts, moved_source.normals[lm_tri], None, nodes, node_n, cell)
        lm_rows = _rows(lm_pts, lm_idx, lm_w, n_nodes)
        lm_b = (lm_to - centre) / size
    t_samples, t_w = tgt.samples(2 * n_nodes, seed=3)
    if len(t_samples) > 4 * n_nodes:
        keep = np.random.default_rng(4).choice(len(t_samples), size=4 * n_nodes, replace=False, p=t_w)
        t_samples = t_samples[keep]
    s_region = regions.target[tgt.closest(t_samples).tri] if regions is not None else None
    iterations, rejected = 0, 0.0
    for level, alpha in enumerate(STIFFNESS):
        far = REJECT_FAR[0] + (REJECT_FAR[1] - REJECT_FAR[0]) * level / max(len(STIFFNESS) - 1, 1)
        for _ in range(STEPS):
            iterations += 1
            if progress is not None:
                progress(iterations)
            at = d @ x
            hit = on_target(at)
            facing = np.einsum("nd,nd->n", _normals_after(x, node_n), tgt.normals[hit.tri]) > NORMAL_DOT
            ok = (hit.distance <= far) & facing & ~tgt.on_rim(hit)
            rejected = 1.0 - float(ok.mean())
            w = sp.diags(ok.astype(np.float64))
            nearest = _nearest_node(at, t_samples, node_region, s_region)
            pull = _rows(nodes[nearest], nearest[:, None], np.ones((len(nearest), 1)), n_nodes)
            blocks = [alpha * stiff, w @ d, np.sqrt(PULL_WEIGHT) * pull]
            rhs = [np.zeros((stiff.shape[0], 3)), w @ hit.point, np.sqrt(PULL_WEIGHT) * t_samples]
            if lm_rows is not None:
                blocks.append(LANDMARK_WEIGHT * lm_rows)
                rhs.append(LANDMARK_WEIGHT * lm_b)
            a = sp.vstack(blocks).tocsc()
            b = np.vstack(rhs)
            normal = (a.T @ a).tocsc() + sp.identity(a.shape[1], format="csc") * 1e-9
            new = splu(normal, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True}).solve(np.asarray(a.T @ b))
            change = float(np.abs(d @ new - at).max()) if len(at) else 0.0
            x = new
            if change < CONVERGED:
                break
        # soften only while the fit needs it: a soft fit of a surface already reached slides along it
        reached = on_target(d @ x).distance
        if rejected <= FITTED_REJECTED and float(np.mean(reached)) <= FITTED_DISTANCE:
            break
    idx, w_s = _spread_weights(pts, vnorm, labels, nodes, node_n, cell)
    fitted = _rows(pts, idx, w_s, n_nodes) @ x
    figures = {"proxy_nodes": n_nodes, "iterations": iterations, "rejected_share": round(rejected, 4)}
    return fitted * size + centre, figures
