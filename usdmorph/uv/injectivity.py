"""Folds and overlaps of a chart layout, and the repair that removes them (numpy; the crossing
sweep compiled, ``_kernels/charts.py``).

A chart is injective when no triangle is turned over against the rest of it (locally
injective) and its boundary does not cross itself; with both, no two of its triangles cover
the same point. ``repair`` moves a chart from an injective start (the better input map's piece)
towards the interpolated layout as far as it stays injective, stiffening the triangles that
would fold first and solving again, so a chart only ever ends no worse than that start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels import charts as _k
from ..mesh import boundary_edges as _mesh_boundary_edges
from ..triangles import degenerate_mask, signed_areas
from .charts import chart_orientation


def boundary_edges(tri_values: np.ndarray) -> np.ndarray:
    """(m, 2) value pairs of the edges used by exactly one triangle (``mesh.boundary_edges``)."""
    return _mesh_boundary_edges(tri_values)


def boundary_crossings(values: np.ndarray, edges: np.ndarray, edge_chart: np.ndarray, count: int,
                       crossed: np.ndarray | None = None) -> np.ndarray:
    """(count,) crossing boundary-edge pairs of each chart, for st ``values`` (k, 2); marks
    the edges involved in ``crossed`` (m,) bool when given."""
    if crossed is None:
        crossed = np.zeros(len(edges), dtype=bool)
    if len(edges) == 0:
        return np.zeros(count, dtype=np.int64)
    xmin = np.minimum(values[edges[:, 0], 0], values[edges[:, 1], 0])
    order = np.lexsort((xmin, edge_chart)).astype(np.int64)
    return _k.crossings(np.ascontiguousarray(values, dtype=np.float64), edges.astype(np.int64),
                      edge_chart.astype(np.int64), order, count, crossed)


@dataclass(frozen=True)
class ChartFaults:
    """Per chart: flipped and degenerate triangles, crossing boundary-edge pairs."""

    flipped: np.ndarray
    degenerate: np.ndarray
    crossings: np.ndarray


def chart_faults(values: np.ndarray, tri_values: np.ndarray, labels: np.ndarray, count: int,
                 edges: np.ndarray, edge_chart: np.ndarray) -> ChartFaults:
    tri_st = values[tri_values]
    _dom, good = chart_orientation(tri_st, labels, count)
    degenerate = degenerate_mask(tri_st)
    flipped = ~good & ~degenerate
    return ChartFaults(
        flipped=np.bincount(labels, weights=flipped, minlength=count).astype(np.int64),
        degenerate=np.bincount(labels, weights=degenerate, minlength=count).astype(np.int64),
        crossings=boundary_crossings(values, edges, edge_chart, count),
    )


def safe_step(start_tri: np.ndarray, end_tri: np.ndarray, orientation: np.ndarray, keep: np.ndarray) -> tuple[float, np.ndarray]:
    """Largest a in [0, 1] such that no ``keep`` triangle of start + a (end - start) turns
    over or loses more than 90 % of its start area, with the triangles that limit it.

    The signed area along the path is a quadratic in a; its first root below the floor in
    (0, 1] is where the triangle would fold.
    """
    d = end_tri - start_tri
    p0, p1, p2 = start_tri[:, 0], start_tri[:, 1], start_tri[:, 2]
    q0, q1, q2 = d[:, 0], d[:, 1], d[:, 2]

    def cross(u, v):
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    e1, e2, f1, f2 = p1 - p0, p2 - p0, q1 - q0, q2 - q0
    # 2 area(a) = c0 + c1 a + c2 a^2, times the chart's orientation: positive while unfolded
    c0 = cross(e1, e2) * orientation
    c1 = (cross(e1, f2) + cross(f1, e2)) * orientation
    c2 = cross(f1, f2) * orientation
    floor = 0.1 * c0
    c0f = c0 - floor
    limit = np.ones(len(c0))
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = c1 * c1 - 4.0 * c2 * c0f
        sq = np.sqrt(np.maximum(disc, 0.0))
        r1 = np.where(c2 != 0, (-c1 - sq) / (2.0 * c2), np.where(c1 != 0, -c0f / c1, np.inf))
        r2 = np.where(c2 != 0, (-c1 + sq) / (2.0 * c2), np.inf)
    for r in (r1, r2):
        hit = (disc >= 0) | (c2 == 0)
        r = np.where(hit & np.isfinite(r) & (r > 0), r, np.inf)
        limit = np.minimum(limit, r)
    limit = np.where(keep, limit, 1.0)
    step = float(min(1.0, limit.min(initial=1.0)))
    return step, keep & (limit < 1.0)


def repair_chart(values_start: np.ndarray, values_end: np.ndarray, tri_values: np.ndarray,
                 resolve, rounds: int = 6) -> tuple[np.ndarray, float, int]:
    """Remove the folds of one chart's layout ``values_end``, no worse than ``values_start``.

    ``tri_values`` (t, 3) indexes the chart's values; ``resolve(stiff, start_values)`` returns
    a new layout in which the ``stiff`` triangles keep their start stretch (turned like the
    interpolation wants them). First the triangles that fold, and their neighbours, stiffen
    round by round until the layout is clean; if that does not do it, the chart moves from
    ``values_start`` towards the last layout as far as it stays injective. Returns (values,
    step along that path (1: the clean layout itself), rounds used); the result has no more
    folds, degenerate triangles or boundary crossings than the start.
    """
    tri0 = values_start[tri_values]
    area0 = signed_areas(tri0)
    labels = np.zeros(len(tri_values), dtype=np.int64)
    dominant, good0 = chart_orientation(tri0, labels, 1)
    orientation = np.full(len(tri_values), dominant[0])
    edges = boundary_edges(tri_values)
    edge_chart = np.zeros(len(edges), dtype=np.int64)
    base = chart_faults(values_start, tri_values, labels, 1, edges, edge_chart)

    def no_worse(values) -> bool:
        f = chart_faults(values, tri_values, labels, 1, edges, edge_chart)
        return f.crossings[0] <= base.crossings[0] and f.flipped[0] <= base.flipped[0] \
            and f.degenerate[0] <= base.degenerate[0]

    stiff = np.zeros(len(tri_values), dtype=bool)
    end = values_end
    used = 0
    for used in range(1, rounds + 1):
        if no_worse(end):
            return end, 1.0, used - 1
        _dom, good = chart_orientation(end[tri_values], labels, 1)
        bad = ~good
        crossed = np.zeros(len(edges), dtype=bool)
        boundary_crossings(end, edges, edge_chart, 1, crossed)
        if np.any(crossed):  # the triangles along a boundary that crosses itself
            bad |= np.isin(tri_values, np.unique(edges[crossed])).any(axis=1)
        # the folding triangles and two rings around them stiffen, so the fold cannot move over
        for _ring in range(2):
            bad = np.isin(tri_values, np.unique(tri_values[bad])).any(axis=1)
        stiff |= bad
        end = resolve(stiff, values_start)
    step, _limiting = safe_step(tri0, end[tri_values], orientation, good0 & (np.abs(area0) > 0))
    step = 0.98 * step if step < 1.0 else 1.0
    for _ in range(30):  # the boundary must not cross itself more than it did at the start
        out = values_start + step * (end - values_start)
        if no_worse(out):
            return out, step, used
        step *= 0.5
    return values_start.copy(), 0.0, used
