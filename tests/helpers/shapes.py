"""Closed test shapes and exact deformations of them, for the shape's path (numpy only)."""

from __future__ import annotations

import numpy as np


def bar(length: float = 4.0, width: float = 1.0, n_long: int = 24, n_side: int = 4):
    """A closed, triangulated box surface along x (centred on the origin): (points, tris),
    outward-facing triangles."""
    xs = np.linspace(-length / 2, length / 2, n_long + 1)
    ys = np.linspace(-width / 2, width / 2, n_side + 1)
    pts, index = [], {}

    def vid(p):
        key = tuple(np.round(p, 9))
        if key not in index:
            index[key] = len(pts)
            pts.append(p)
        return index[key]

    tris = []

    def sheet(u_vals, v_vals, f):
        for i in range(len(u_vals) - 1):
            for j in range(len(v_vals) - 1):
                a, b = vid(f(u_vals[i], v_vals[j])), vid(f(u_vals[i + 1], v_vals[j]))
                c, d = vid(f(u_vals[i + 1], v_vals[j + 1])), vid(f(u_vals[i], v_vals[j + 1]))
                tris.extend([(a, b, c), (a, c, d)])

    h = width / 2
    sheet(xs, ys, lambda x, y: np.array([x, y, h]))
    sheet(ys, xs, lambda y, x: np.array([x, y, -h]))
    sheet(ys, xs, lambda z, x: np.array([x, h, z]))
    sheet(xs, ys, lambda x, z: np.array([x, -h, z]))
    sheet(ys, ys, lambda y, z: np.array([length / 2, y, z]))
    sheet(ys, ys, lambda z, y: np.array([-length / 2, y, z]))
    points, tris = np.array(pts, dtype=np.float64), np.array(tris, dtype=np.int64)
    q = points[tris]
    vol = np.einsum("ti,ti->t", q[:, 0], np.cross(q[:, 1], q[:, 2])).sum() / 6.0
    if vol < 0:
        tris = tris[:, [0, 2, 1]]
    return points, tris


def twist(points: np.ndarray, degrees: float, length: float = 4.0) -> np.ndarray:
    """Turn each cross-section about x by ``degrees`` x (x / length + 1/2)."""
    a = np.radians(degrees) * (points[:, 0] / length + 0.5)
    c, s = np.cos(a), np.sin(a)
    return np.stack([points[:, 0], c * points[:, 1] - s * points[:, 2], s * points[:, 1] + c * points[:, 2]], axis=1)


def bend(points: np.ndarray, degrees: float, length: float = 4.0) -> np.ndarray:
    """Bend the bar's x axis into an arc of ``degrees`` in the x-y plane, lengths kept along it."""
    total = np.radians(degrees)
    radius = length / total
    a = points[:, 0] / length * total
    r = radius - points[:, 1]
    return np.stack([r * np.sin(a), radius - r * np.cos(a), points[:, 2]], axis=1)


def rotation(axis, degrees: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    axis /= np.linalg.norm(axis)
    a = np.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k


def cell_uvs(count: int, margin: float = 0.1) -> np.ndarray:
    """(3 count, 2) faceVarying st giving each of ``count`` triangles its own cell of a square
    grid (corners ``margin`` inside it): a map with no collapsed triangle on any closed shape."""
    grid = int(np.ceil(np.sqrt(count)))
    cell = np.stack([np.arange(count) % grid, np.arange(count) // grid], 1)[:, None, :]
    corners = np.array([[margin, margin], [1 - margin, margin], [margin, 1 - margin]])
    return ((cell + corners[None]) / grid).reshape(-1, 2)
