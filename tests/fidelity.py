"""Measuring a warp against the exact answer (shared by the tests and benchmarks)."""

from __future__ import annotations

import numpy as np

from usdmorph.raster import uv_to_pixel


def bilinear(img: np.ndarray, st: np.ndarray) -> np.ndarray:
    """Bilinear lookup (clamped) of img (h, w, c) at st (k, 2) with usdmorph's convention."""
    h, w = img.shape[:2]
    px = uv_to_pixel(st, w, h)
    x0 = np.floor(px[:, 0]).astype(int)
    y0 = np.floor(px[:, 1]).astype(int)
    ax = (px[:, 0] - x0)[:, None]
    ay = (px[:, 1] - y0)[:, None]
    x0c, x1c = np.clip(x0, 0, w - 1), np.clip(x0 + 1, 0, w - 1)
    y0c, y1c = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    top = img[y0c, x0c] * (1 - ax) + img[y0c, x1c] * ax
    bot = img[y1c, x0c] * (1 - ax) + img[y1c, x1c] * ax
    return top * (1 - ay) + bot * ay


def interior_points(tri_a: np.ndarray, tri_b: np.ndarray, n: int, seed: int = 0, margin: float = 0.15):
    """Random surface points as barycentric samples away from triangle edges: returns their
    st in map a and map b (both (n, 2))."""
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(tri_a), n)
    w = rng.dirichlet((4.0, 4.0, 4.0), n)
    w = np.where(w.min(axis=1, keepdims=True) < margin, np.full_like(w, 1 / 3), w)
    return np.einsum("ij,ijk->ik", w, tri_a[k]), np.einsum("ij,ijk->ik", w, tri_b[k])


def psnr(a: np.ndarray, b: np.ndarray, peak: float = 1.0) -> float:
    mse = float(np.mean((np.asarray(a, float) - np.asarray(b, float)) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(peak * peak / mse)
