"""Seam-aware gutters: the texels just outside a chart show the surface beyond its seam.

A seam of the shared map is a mesh edge whose two triangles use different ``st`` values on it.
On the surface the chart A on one side continues into chart B on the other; in the texture they
lie apart, with a gutter round each. A filter (bilinear, bicubic, and every MIP level a renderer
averages) that looks up a point on the seam reads gutter texels too. If the gutter repeats A's
border colour, the two sides disagree by the texture's change over the filter's reach; if it
shows what B shows at the same surface points, they agree.

So each gutter texel g near a seam edge e of chart A is carried across e by the similarity that
lays A's copy of e onto B's copy (mirrored when B is the mirror image of A there), to a point
S(g) inside chart B; g takes the shared-map triangle of B under S(g) and its barycentric
coordinates there, and is then warped like any texel inside a chart. Each gutter texel belongs
to the chart whose seam is nearest (halfway across the gap to the next chart); texels beyond
``reach`` or near open borders keep the raster's ring and the dilation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels import seams as _k
from ..mesh import triangle_edges
from ..triangles import islands


@dataclass(frozen=True)
class Seams:
    """Directed seam edges of a shared map (each seam once from either side).

    tri_a, tri_b : (e,) int64, the triangle the gutter belongs to and the one across the seam.
    a : (e, 2) int64, local corners (0-2) of the edge's two mesh points in ``tri_a``;
    b : (e, 2) int64, the same two points' local corners in ``tri_b``.
    chart : (t,) int64, chart (island) of every triangle of the shared map.
    """

    tri_a: np.ndarray
    tri_b: np.ndarray
    a: np.ndarray
    b: np.ndarray
    chart: np.ndarray

    def __len__(self) -> int:
        return len(self.tri_a)

    def within(self, tri_label: np.ndarray) -> Seams:
        """Only the seam edges whose two triangles share a label (``tri_label`` (t,)): a baked
        side's cuts where two materials meet are edges of the surface's look, which a gutter
        must not carry across (each material's own colours dilate there instead)."""
        keep = tri_label[self.tri_a] == tri_label[self.tri_b]
        return Seams(self.tri_a[keep], self.tri_b[keep], self.a[keep], self.b[keep], self.chart)


def find_seams(tri_points: np.ndarray, tri_values: np.ndarray) -> Seams:
    """The seams of a shared map.

    tri_points : (t, 3) int, mesh point of each triangle corner; tri_values : (t, 3) int, its
    shared-map value. An edge with more than two triangles (non-manifold) is not a seam.
    """
    tri_points = np.asarray(tri_points, dtype=np.int64)
    tri_values = np.asarray(tri_values, dtype=np.int64)
    t = len(tri_points)
    _n, chart = islands(tri_values) if t else (0, np.zeros(0, np.int64))
    empty = np.zeros(0, np.int64)
    if t == 0:
        return Seams(empty, empty, np.zeros((0, 2), np.int64), np.zeros((0, 2), np.int64), chart)
    local = np.array([[0, 1], [1, 2], [2, 0]])
    tri = np.repeat(np.arange(t), 3)
    li = np.tile(local[:, 0], t)
    lj = np.tile(local[:, 1], t)
    edges = triangle_edges(tri_points).reshape(-1, 2)  # triangle by triangle: li -> lj
    p, q = edges[:, 0], edges[:, 1]
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    key = lo * (int(tri_points.max()) + 1) + hi
    order = np.argsort(key, kind="stable")
    k = key[order]
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    count = np.diff(np.r_[start, len(k)])
    pair = start[count == 2]
    e0, e1 = order[pair], order[pair + 1]
    # the local corner of the lower and the higher mesh point in each of the two triangles
    def ends(e):
        lower = np.where(p[e] == lo[e], li[e], lj[e])
        upper = np.where(p[e] == lo[e], lj[e], li[e])
        return lower, upper

    l0, u0 = ends(e0)
    l1, u1 = ends(e1)
    t0, t1 = tri[e0], tri[e1]
    seam = (tri_values[t0, l0] != tri_values[t1, l1]) | (tri_values[t0, u0] != tri_values[t1, u1])
    t0, t1, l0, u0, l1, u1 = t0[seam], t1[seam], l0[seam], u0[seam], l1[seam], u1[seam]
    a = np.concatenate([np.stack([l0, u0], 1), np.stack([l1, u1], 1)])
    b = np.concatenate([np.stack([l1, u1], 1), np.stack([l0, u0], 1)])
    return Seams(tri_a=np.concatenate([t0, t1]), tri_b=np.concatenate([t1, t0]), a=a, b=b, chart=chart)


def continue_across(tri_px: np.ndarray, seams: Seams, inside: np.ndarray, tri_id: np.ndarray, bary: np.ndarray,
                    reach: float) -> np.ndarray:
    """Fill ``tri_id`` / ``bary`` (h, w) in place for gutter texels within ``reach`` texels of
    a seam (``tri_px`` (t, 3, 2): the shared-map triangles in pixel coordinates). Returns the
    (h, w) bool mask of texels it filled."""
    if len(seams) == 0 or reach <= 0:
        return np.zeros(inside.shape, dtype=bool)
    best = _k.continue_across(np.ascontiguousarray(tri_px, dtype=np.float64), seams.tri_a, seams.tri_b,
                     np.ascontiguousarray(seams.a), np.ascontiguousarray(seams.b), seams.chart,
                     inside, tri_id, bary, float(reach))
    return np.isfinite(best)
