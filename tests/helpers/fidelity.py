"""Measuring a warp against the exact answer (shared by the tests and benchmarks)."""

from __future__ import annotations

import numpy as np

from usdmorph.raster import uv_to_pixel
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.gutter import dilate_gutter
from usdmorph.warp.seams import find_seams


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


# seams: a texture painted from the surface, and points on both sides of every seam

def mip_box(img: np.ndarray) -> np.ndarray:
    """The next MIP level: 2x2 box average (what maketx --tiled writes, for even sizes)."""
    h, w = img.shape[0] // 2 * 2, img.shape[1] // 2 * 2
    return img[:h, :w].reshape(h // 2, 2, w // 2, 2, -1).mean(axis=(1, 3))


def surface_colour(p: np.ndarray) -> np.ndarray:
    """A smooth colour field of points on the unit sphere (..., 3) -> (..., 3) in [0.1, 0.9]."""
    return 0.5 + 0.4 * np.stack([np.sin(3 * p[..., 0] + 1), np.cos(2 * p[..., 1] - p[..., 2]), np.sin(2.5 * p[..., 2])], -1)


def paint(uv, tris, points, indices, size: int, seamless: bool = False, reach: float = 8.0) -> np.ndarray:
    """The texture of a UV map showing ``surface_colour``. A 'bleed' painter (the default) paints
    the islands and 4 texels around them with the colour of their nearest border point and
    dilates the rest of the gutter; a ``seamless`` one paints the gutter near seams with the
    surface across them (usdmorph's own seam-aware gutter, as a texture baker would)."""
    tri_st = uv.corners()[tris.corners]
    seams = find_seams(indices[tris.corners], uv.corner_index[tris.corners]) if seamless else None
    cov = compute_coverage(tri_st, (size, size), ring=4, seams=seams, reach=reach)
    img = np.zeros((size, size, 3), np.float32)
    hit = cov.tri_id >= 0
    k = cov.tri_id[hit]
    p = np.einsum("nj,njc->nc", cov.bary[hit].astype(np.float64), points[indices[tris.corners]][k])
    img[hit] = surface_colour(p / np.linalg.norm(p, axis=1, keepdims=True))
    dilate_gutter(img, hit)
    return img


def seam_points(shared, tris, indices, samples=(0.25, 0.5, 0.75)):
    """(n, 2) st on one side and (n, 2) on the other of every seam edge, at ``samples``."""
    corner_val = shared.corner_index[tris.corners]  # (t, 3)
    corner_pt = indices[tris.corners]
    rows = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        pa, pb = corner_pt[:, a], corner_pt[:, b]
        flip = pa > pb
        key = np.where(flip, pb, pa) * (indices.max() + 1) + np.where(flip, pa, pb)
        va, vb = np.where(flip, corner_val[:, b], corner_val[:, a]), np.where(flip, corner_val[:, a], corner_val[:, b])
        rows.append(np.stack([key, va, vb], axis=1))
    e = np.concatenate(rows)
    order = np.argsort(e[:, 0], kind="stable")
    e = e[order]
    same = e[1:, 0] == e[:-1, 0]
    first, second = e[:-1][same], e[1:][same]
    seam = (first[:, 1] != second[:, 1]) | (first[:, 2] != second[:, 2])
    first, second = first[seam], second[seam]
    v = shared.values
    side_a, side_b = [], []
    for s in samples:
        side_a.append((1 - s) * v[first[:, 1]] + s * v[first[:, 2]])
        side_b.append((1 - s) * v[second[:, 1]] + s * v[second[:, 2]])
    return np.concatenate(side_a), np.concatenate(side_b)
