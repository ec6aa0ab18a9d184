"""Texture-coordinate transforms, as the shading networks define them, in one form: the affine
map ``st' = M st + t`` a texture is looked up at, held as ((m00, m01, t0), (m10, m11, t1)).

- ``UsdTransform2d`` (UsdPreviewSurface): scale, then rotate counter-clockwise by ``rotation``
  degrees, then translate.
- MaterialX ``place2d`` (its node graph in MaterialX's standard library): about ``pivot``,
  divide by ``scale``, rotate by ``rotate`` degrees (MaterialX's ``rotate2d`` turns clockwise),
  subtract ``offset``; ``operationorder`` 1 offsets before rotating and scales last.
- MaterialX ``tiledimage``: ``st * uvtiling - uvoffset``.

() stands for the identity everywhere (nothing authored), so untransformed inputs stay as they were.
"""

from __future__ import annotations

import math

import numpy as np

IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def _affine(m: np.ndarray, t: np.ndarray) -> tuple:
    out = tuple(tuple(float(v) for v in (*m[i], t[i])) for i in range(2))
    return () if np.allclose(np.array(out), np.array(IDENTITY), rtol=0.0, atol=1e-12) else out


def _rotation(degrees: float) -> np.ndarray:
    a = math.radians(degrees)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def transform2d(scale=(1.0, 1.0), rotation: float = 0.0, translation=(0.0, 0.0)) -> tuple:
    """UsdTransform2d's map."""
    m = _rotation(rotation) @ np.diag(np.asarray(scale, dtype=np.float64))
    return _affine(m, np.asarray(translation, dtype=np.float64))


def place2d(pivot=(0.0, 0.0), scale=(1.0, 1.0), rotate: float = 0.0, offset=(0.0, 0.0), order: int = 0) -> tuple:
    """MaterialX place2d's map (operationorder 0: scale, rotate, offset; 1: offset, rotate, scale)."""
    p, o = np.asarray(pivot, dtype=np.float64), np.asarray(offset, dtype=np.float64)
    s = np.diag(1.0 / np.asarray(scale, dtype=np.float64))
    r = _rotation(-rotate)
    if order == 0:
        m = r @ s
        return _affine(m, -m @ p - o + p)
    m = s @ r
    return _affine(m, -m @ (p + o) + p)


def tiled(uvtiling=(1.0, 1.0), uvoffset=(0.0, 0.0)) -> tuple:
    """MaterialX tiledimage's map."""
    return _affine(np.diag(np.asarray(uvtiling, dtype=np.float64)), -np.asarray(uvoffset, dtype=np.float64))


def compose(outer: tuple, inner: tuple) -> tuple:
    """The map ``outer(inner(st))``."""
    if not outer:
        return inner
    if not inner:
        return outer
    a, b = np.array(outer), np.array(inner)
    m = a[:, :2] @ b[:, :2]
    return _affine(m, a[:, :2] @ b[:, 2] + a[:, 2])


def apply(transform: tuple, st: np.ndarray) -> np.ndarray:
    """``st`` (..., 2) through ``transform`` (unchanged for ())."""
    if not transform:
        return st
    a = np.array(transform, dtype=np.float64)
    return np.asarray(st, dtype=np.float64) @ a[:, :2].T + a[:, 2]
