"""Charts of the shared UV map and the closed-form alignment of their two pieces (numpy only).

A chart is a set of triangles connected through shared UV values, where two corners share a
value only when they share one in both input maps (``uv/rotate.shared_corner_index``): the mesh is
cut along the union of both maps' seams, so each chart is one piece of the source map and one
piece of the target map. Each chart's source piece is then moved onto its target piece by the
least-squares similarity (rotation, uniform scale, translation, and a reflection when the two
pieces are mirror images), the per-chart version of the thesis's one global rotation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..triangles import degenerate_mask, islands, signed_areas


def chart_orientation(tri_st: np.ndarray, labels: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Per chart the dominant orientation (+1 counter-clockwise, -1 clockwise, by signed area),
    and per triangle whether it is good: not degenerate and turned like the rest of its chart."""
    areas = signed_areas(tri_st)
    degenerate = degenerate_mask(tri_st)
    weight = np.where(degenerate, 0.0, areas)
    dominant = np.sign(np.bincount(labels, weights=weight, minlength=count))
    dominant[dominant == 0] = 1.0
    good = (~degenerate) & (np.sign(areas) == dominant[labels])
    return dominant, good


@dataclass(frozen=True)
class ChartAlignment:
    """Per chart c the similarity taking source st onto target st: y = scale * R x + offset,
    with R a rotation by ``angle`` after a reflection of x (s -> -s) where ``mirrored``."""

    angle: np.ndarray  # (n,) radians
    scale: np.ndarray  # (n,)
    mirrored: np.ndarray  # (n,) bool
    offset: np.ndarray  # (n, 2)

    def apply(self, st: np.ndarray, chart: np.ndarray) -> np.ndarray:
        """(m, 2) st of values belonging to charts ``chart`` (m,) -> aligned st."""
        x = np.array(st, dtype=np.float64, copy=True)
        x[self.mirrored[chart], 0] *= -1.0
        c, s = np.cos(self.angle[chart]), np.sin(self.angle[chart])
        k = self.scale[chart]
        out = np.empty_like(x)
        out[:, 0] = k * (c * x[:, 0] - s * x[:, 1])
        out[:, 1] = k * (s * x[:, 0] + c * x[:, 1])
        return out + self.offset[chart]


def chart_labels(tri_values: np.ndarray) -> tuple[int, np.ndarray]:
    """(count, (t,) chart of each triangle) from the shared map's corner values (t, 3)."""
    return islands(tri_values)


def align_charts(src_tri: np.ndarray, tgt_tri: np.ndarray, labels: np.ndarray, count: int,
                 weight: np.ndarray) -> ChartAlignment:
    """Least-squares similarity per chart from its source piece onto its target piece.

    A chart is mirrored when its two pieces' dominant orientations differ; the source piece is
    then reflected first, so the fit is a proper rotation. The rotation is the Procrustes one,
    arg sum w conj(a) b over the corners (a, b centred on the chart's weighted centroids); the
    scale is the square root of the ratio of the pieces' areas, so a chart keeps the target
    piece's size whatever its shape; ``weight`` (t,) is each triangle's share (its 3D area).
    """
    src_dom, _ = chart_orientation(src_tri, labels, count)
    tgt_dom, _ = chart_orientation(tgt_tri, labels, count)
    mirrored = src_dom != tgt_dom
    a = np.array(src_tri, dtype=np.float64, copy=True)
    a[mirrored[labels], :, 0] *= -1.0
    b = np.asarray(tgt_tri, dtype=np.float64)
    w = np.repeat(np.asarray(weight, dtype=np.float64), 3)
    lab3 = np.repeat(labels, 3)
    wsum = np.bincount(lab3, weights=w, minlength=count)
    wsum_safe = np.where(wsum > 0, wsum, 1.0)
    a2, b2 = a.reshape(-1, 2), b.reshape(-1, 2)
    ca = np.stack([np.bincount(lab3, weights=w * a2[:, i], minlength=count) for i in (0, 1)], axis=1) / wsum_safe[:, None]
    cb = np.stack([np.bincount(lab3, weights=w * b2[:, i], minlength=count) for i in (0, 1)], axis=1) / wsum_safe[:, None]
    da, db = a2 - ca[lab3], b2 - cb[lab3]
    cross = np.bincount(lab3, weights=w * (da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0]), minlength=count)
    dot = np.bincount(lab3, weights=w * (da[:, 0] * db[:, 0] + da[:, 1] * db[:, 1]), minlength=count)
    angle = np.arctan2(cross, dot)
    area_a = np.bincount(labels, weights=np.abs(signed_areas(a)), minlength=count)
    area_b = np.bincount(labels, weights=np.abs(signed_areas(b)), minlength=count)
    scale = np.where((area_a > 0) & (area_b > 0), np.sqrt(area_b / np.where(area_a > 0, area_a, 1.0)), 1.0)
    c, s = np.cos(angle), np.sin(angle)
    # offset: the rotated, scaled source centroid lands on the target centroid
    rot_ca = np.stack([c * ca[:, 0] - s * ca[:, 1], s * ca[:, 0] + c * ca[:, 1]], axis=1) * scale[:, None]
    return ChartAlignment(angle=angle, scale=scale, mirrored=mirrored, offset=cb - rot_ca)
