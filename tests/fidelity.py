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


def at_texel_centres(coverage, input_tri: np.ndarray, margin: int = 4):
    """The interior texels of a coverage (``margin`` texels inside the islands) and the st in
    the input map their centres stand for: (mask (h, w) bool, st (n, 2))."""
    from scipy import ndimage

    interior = ndimage.binary_erosion(coverage.inside, iterations=margin)
    k = coverage.tri_id[interior]
    st = np.einsum("nj,njc->nc", coverage.bary[interior].astype(np.float64), input_tri[k])
    return interior, st


def sharp_pattern(st: np.ndarray, cycles: float = 100.0) -> np.ndarray:
    """A colour field of st with detail at ``cycles`` periods across the texture (about 20
    texels a period at 2048²): bilinear lookups lose about 50 dB on it, sharper filters less."""
    s, t = st[..., 0], st[..., 1]
    f = cycles
    return np.stack([0.5 + 0.4 * np.sin(2 * np.pi * f * s) * np.cos(2 * np.pi * f * 0.7 * t),
                     0.5 + 0.4 * np.cos(2 * np.pi * (f * 0.8 * s + f * 0.5 * t)),
                     0.5 + 0.3 * np.sin(2 * np.pi * f * 1.1 * (s - t))], axis=-1)
